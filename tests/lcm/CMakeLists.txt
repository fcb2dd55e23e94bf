# The LCM bus (issue 5): converters and LcmBus over memq:// and file:// logs, the lcmlog source
# (record -> replay bit-exact, same trajectory, truncated and corrupt logs), `splatmap record`,
# and a daemon-written log decoded by PyPI lcm with lcm-gen Python types.
set(_lcm_defs
  ${PROJECT_SOURCE_DIR}/idl/lcm/pose_t.lcm
  ${PROJECT_SOURCE_DIR}/idl/lcm/status_t.lcm
  ${PROJECT_SOURCE_DIR}/idl/lcm/map_chunk_t.lcm
  ${PROJECT_SOURCE_DIR}/idl/lcm/rgbd_frame_t.lcm)
set(_lcm_py_out ${CMAKE_CURRENT_BINARY_DIR}/lcm_py)
add_custom_command(OUTPUT ${_lcm_py_out}/splatmap_lcm/__init__.py
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${_lcm_py_out}/splatmap_lcm
  COMMAND ${SPLATMAP_LCM_GEN} -p --ppath ${_lcm_py_out} ${_lcm_defs}
  DEPENDS ${_lcm_defs}
  COMMENT "lcm-gen -p idl/lcm (Python types for the decode test)")
add_custom_target(splatmap_test_lcm_py DEPENDS ${_lcm_py_out}/splatmap_lcm/__init__.py)

splatmap_add_test(NAME splatmap_test_lcm LABEL bus
  SOURCES test_lcm_messages.cpp test_lcm_bus.cpp test_lcmlog_source.cpp test_lcm_replay.cpp
          test_lcm_python.cpp test_record_cli.cpp
  LIBS splatmap_bus splatmap_io splatmap_core splatmap_drivers splatmap_runtime nlohmann_json::nlohmann_json)
target_compile_definitions(splatmap_test_lcm PRIVATE
  SPLATMAP_LCM_PY_DIR="${_lcm_py_out}"
  SPLATMAP_CLI="$<TARGET_FILE:splatmap>")
add_dependencies(splatmap_test_lcm splatmap_test_lcm_py splatmap)
