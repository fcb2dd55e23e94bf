# Deployment checks (label unit), plain CTest scripts:
#   deploy_unit_verify   the systemd unit, ExecStart pointed at the built splatmapd, passes
#                        `systemd-analyze verify` with no warning (skips when systemd-analyze is
#                        missing: deploy/install-deps.sh installs package systemd)
#   deploy_install       `cmake --install` into a DESTDIR puts every file in its place, and the
#                        installed unit verifies inside that root
# They need the whole build (cmake --install installs both binaries).

# The unit as installed, except that ExecStart is the built splatmapd (a generator expression,
# so configure_file first, then file(GENERATE)).
splatmapd_configure_unit("${CMAKE_CURRENT_BINARY_DIR}/splatmapd.service.genex"
  "$<TARGET_FILE_DIR:splatmapd>")
file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/unit/splatmapd.service"
  INPUT "${CMAKE_CURRENT_BINARY_DIR}/splatmapd.service.genex")

add_test(NAME deploy_unit_verify
  COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh" "${CMAKE_CURRENT_BINARY_DIR}/unit/splatmapd.service")

# What the install must contain, relative to DESTDIR (absolute install paths).
set(_expected
  "${CMAKE_INSTALL_FULL_BINDIR}/splatmapd"
  "${CMAKE_INSTALL_FULL_BINDIR}/splatmap"
  "${CMAKE_INSTALL_PREFIX}/${SPLATMAP_UNIT_DIR}/splatmapd.service"
  "${SPLATMAP_CONFIG_DIR}/splatmapd.env"
  "${SPLATMAP_CONFIG_DIR}/cyclonedds.xml")
if(EXISTS "${SPLATMAP_DEPLOY_DIR}/config/splatmapd.yaml")
  list(APPEND _expected "${SPLATMAP_CONFIG_DIR}/splatmapd.yaml")
endif()
foreach(_name synthetic-demo.yaml tum-replay.yaml robot-camera.yaml low-power.yaml robot-lan.xml loopback.xml)
  list(APPEND _expected "${CMAKE_INSTALL_FULL_DATADIR}/splatmap/examples/${_name}")
endforeach()
add_test(NAME deploy_install
  COMMAND "${SPLATMAP_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/check_install.py"
    --cmake "${CMAKE_COMMAND}" --build-dir "${PROJECT_BINARY_DIR}"
    --work-dir "${CMAKE_CURRENT_BINARY_DIR}/install-root"
    --bindir "${CMAKE_INSTALL_FULL_BINDIR}"
    --config-dir "${SPLATMAP_CONFIG_DIR}"
    --loopback "${SPLATMAP_DEPLOY_DIR}/cyclonedds/loopback.xml"
    --unit "${CMAKE_INSTALL_PREFIX}/${SPLATMAP_UNIT_DIR}/splatmapd.service"
    --expect ${_expected})
set_tests_properties(deploy_unit_verify deploy_install PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
