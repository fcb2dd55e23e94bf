# Independent bus clients in Python (dds_client.py, cdds11_peer.py, lcm_log_client.py; each
# script's docstring says how to run it). At build time, target
# splatmap_interop_types generates their message types from the same definitions as the daemon:
#   ${SPLATMAP_INTEROP_TYPES_DIR}   idlc -l py packages (geometry_msgs, splatmap, ...) and
#                                   lcm-gen -p packages (splatmap_lcm)
# It needs SPLATMAP_PYTHON with cyclonedds 0.10.2 (deploy/install-deps.sh builds it into .venv).
# Without it: under CI=true configuring fails; otherwise one test, interop_prerequisites, stands
# for the others and is reported skipped, saying what is missing.
execute_process(
  COMMAND "${SPLATMAP_PYTHON}" -c
    "import importlib.metadata as m, sys; import cyclonedds, lcm, numpy; sys.exit(m.version('cyclonedds') != '0.10.2')"
  RESULT_VARIABLE _interop_python_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _interop_python_ok EQUAL 0)
  set(_why "${SPLATMAP_PYTHON} lacks cyclonedds 0.10.2, lcm or numpy (deploy/install-deps.sh)")
  if("$ENV{CI}" STREQUAL "true")
    message(FATAL_ERROR "interop: CI=true and a prerequisite is missing: ${_why}")
  endif()
  message(WARNING "interop: ${_why}: the interop tests are reported skipped")
  add_test(NAME interop_prerequisites
    COMMAND sh -c "echo 'SKIP: ${_why}'; exit 77")
  set_tests_properties(interop_prerequisites PROPERTIES LABELS bus SKIP_RETURN_CODE 77)
  return()
endif()

set(SPLATMAP_INTEROP_TYPES_DIR "${CMAKE_CURRENT_BINARY_DIR}/py" CACHE INTERNAL
  "Generated Python bus types of the interop clients")
file(GLOB _idl_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/idl/dds/*.idl")
file(GLOB _lcm_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/idl/lcm/*.lcm")
set(_stamp "${CMAKE_CURRENT_BINARY_DIR}/py.stamp")
add_custom_command(OUTPUT "${_stamp}"
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/gen_types.py"
    --idlc "${SPLATMAP_IDLC}" --lcm-gen "${SPLATMAP_LCM_GEN}"
    --out "${SPLATMAP_INTEROP_TYPES_DIR}" --stamp "${_stamp}"
    --idl ${_idl_files} --lcm ${_lcm_files}
  DEPENDS ${_idl_files} ${_lcm_files} "${CMAKE_CURRENT_SOURCE_DIR}/gen_types.py"
  COMMENT "Python bus types (idlc -l py, lcm-gen -p) for the interop clients")
add_custom_target(splatmap_interop_types ALL DEPENDS "${_stamp}")

# Self-contained check of the DDS client (no daemon): a Python 0.10.2 publisher of the same
# generated types, and the client joining late, over Cyclone DDS on loopback.
add_test(NAME interop_dds_client_fixture
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/run_fixture_check.py"
    --types "${SPLATMAP_INTEROP_TYPES_DIR}" --work-dir "${CMAKE_CURRENT_BINARY_DIR}/fixture-check")
set_tests_properties(interop_dds_client_fixture PROPERTIES LABELS bus TIMEOUT 120
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")

# Self-contained check of the LCM log client: a log written with PyPI lcm, decoded by the client.
add_test(NAME interop_lcm_log_client
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/run_lcm_log_check.py"
    --types "${SPLATMAP_INTEROP_TYPES_DIR}" --work-dir "${CMAKE_CURRENT_BINARY_DIR}/lcm-log-check")
set_tests_properties(interop_lcm_log_client PROPERTIES LABELS bus TIMEOUT 60)

# End to end against the real daemon: splatmapd (synthetic source) publishing to the DDS client, a
# late-joining DDS client and the Cyclone 11 peer, then its file:// LCM log decoded by the LCM
# client; poses and maps are compared with the daemon's final snapshot on disk.
add_test(NAME interop_daemon
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/run_daemon_check.py"
    --daemon "$<TARGET_FILE:splatmapd>" --types "${SPLATMAP_INTEROP_TYPES_DIR}"
    --work-dir "${CMAKE_CURRENT_BINARY_DIR}/daemon-check")
set_tests_properties(interop_daemon PROPERTIES LABELS bus TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")

# Bus masks end to end: mask_publisher.py (the example segmenter client) feeds splatmapd's
# masking.semantic bus over Cyclone DDS on loopback while it replays a recorded walking person;
# the daemon's LCM status must count every mask and report the IoU against the ground truth.
add_test(NAME interop_mask_bus
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/run_mask_bus_check.py"
    --daemon "$<TARGET_FILE:splatmapd>" --splatmap "$<TARGET_FILE:splatmap>"
    --types "${SPLATMAP_INTEROP_TYPES_DIR}" --work-dir "${CMAKE_CURRENT_BINARY_DIR}/mask-bus-check")
set_tests_properties(interop_mask_bus PROPERTIES LABELS bus TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")

# Hostile peers: splatmapd alone, then beside reliable KEEP_ALL readers that never read and a
# participant joining and leaving every 0.5 s; poses must keep their rate, memory and errors
# must not grow.
add_test(NAME interop_hostile_peers
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/run_hostile_peers_check.py"
    --daemon "$<TARGET_FILE:splatmapd>" --types "${SPLATMAP_INTEROP_TYPES_DIR}"
    --work-dir "${CMAKE_CURRENT_BINARY_DIR}/hostile-peers-check")
set_tests_properties(interop_hostile_peers PROPERTIES LABELS bus TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")
