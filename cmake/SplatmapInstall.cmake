# Install layout and the Debian package. The binaries (splatmapd, splatmap) install themselves in
# service/CMakeLists.txt; this adds the systemd unit, the configuration and the examples:
#   <prefix>/lib/systemd/system/splatmapd.service       ExecStart=<bindir>/splatmapd
#   <sysconfdir>/splatmapd/{splatmapd.yaml, cyclonedds.xml (loopback), splatmapd.env}
#   <datadir>/splatmap/examples/{*.yaml, robot-lan.xml, loopback.xml}
# sysconfdir is GNUInstallDirs' full path: /etc for the prefix /usr (the Debian package), else
# <prefix>/etc. The unit and the env file name these absolute paths, so configure with the
# prefix you install to (a staged install uses DESTDIR, which keeps them right).
# Debian package: cmake -DCMAKE_INSTALL_PREFIX=/usr ... && cmake --build B && cpack -G DEB (in B).
include(GNUInstallDirs)

set(SPLATMAP_DEPLOY_DIR "${PROJECT_SOURCE_DIR}/deploy")
set(SPLATMAP_UNIT_DIR "lib/systemd/system")  # relative to the prefix; systemd searches both
set(SPLATMAP_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/splatmapd")
set(SPLATMAP_EXAMPLES_DIR "${CMAKE_INSTALL_DATADIR}/splatmap/examples")

# splatmapd_configure_unit(OUT BINDIR): the unit with ExecStart in BINDIR (tests point it at the
# build tree) and the configuration in the install's sysconfdir.
function(splatmapd_configure_unit out bindir)
  set(bindir "${bindir}")
  set(sysconfdir "${CMAKE_INSTALL_FULL_SYSCONFDIR}")
  configure_file("${SPLATMAP_DEPLOY_DIR}/systemd/splatmapd.service.in" "${out}" @ONLY)
endfunction()

splatmapd_configure_unit("${PROJECT_BINARY_DIR}/deploy/splatmapd.service"
  "${CMAKE_INSTALL_FULL_BINDIR}")
set(sysconfdir "${CMAKE_INSTALL_FULL_SYSCONFDIR}")
set(datadir "${CMAKE_INSTALL_FULL_DATADIR}")
configure_file("${SPLATMAP_DEPLOY_DIR}/systemd/splatmapd.env.in"
  "${PROJECT_BINARY_DIR}/deploy/splatmapd.env" @ONLY)

install(FILES "${PROJECT_BINARY_DIR}/deploy/splatmapd.service" DESTINATION "${SPLATMAP_UNIT_DIR}")
install(FILES "${PROJECT_BINARY_DIR}/deploy/splatmapd.env" DESTINATION "${SPLATMAP_CONFIG_DIR}")
install(FILES "${SPLATMAP_DEPLOY_DIR}/cyclonedds/loopback.xml" DESTINATION "${SPLATMAP_CONFIG_DIR}"
  RENAME cyclonedds.xml)
set(SPLATMAP_CONFFILES splatmapd.env cyclonedds.xml)
# The main, fully documented config (every key with its default).
if(EXISTS "${SPLATMAP_DEPLOY_DIR}/config/splatmapd.yaml")
  install(FILES "${SPLATMAP_DEPLOY_DIR}/config/splatmapd.yaml" DESTINATION "${SPLATMAP_CONFIG_DIR}")
  list(APPEND SPLATMAP_CONFFILES splatmapd.yaml)
endif()

set(_examples)
foreach(_name synthetic-demo.yaml tum-replay.yaml robot-camera.yaml low-power.yaml slam.yaml)
  if(EXISTS "${SPLATMAP_DEPLOY_DIR}/config/${_name}")
    list(APPEND _examples "${SPLATMAP_DEPLOY_DIR}/config/${_name}")
  endif()
endforeach()
install(FILES ${_examples}
  "${SPLATMAP_DEPLOY_DIR}/cyclonedds/robot-lan.xml"
  "${SPLATMAP_DEPLOY_DIR}/cyclonedds/loopback.xml"
  DESTINATION "${SPLATMAP_EXAMPLES_DIR}")

# Debian package "splatmap" (cpack -G DEB). Runtime dependencies come from dpkg-shlibdeps where it
# exists (it reads the binaries' NEEDED entries); otherwise from the Debian 12 names below.
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "splatmap")
set(CPACK_PACKAGE_VENDOR "splatmap")
set(CPACK_PACKAGE_CONTACT "splatmap maintainers <splatmap@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${CPACK_PACKAGE_CONTACT}")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "cyclonedds-tools, liblcm-bin")
# Installed binaries without their debug info (RelWithDebInfo: about 110 MB each, 2 MB stripped).
set(CPACK_STRIP_FILES ON)
find_program(SPLATMAP_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(SPLATMAP_DPKG_SHLIBDEPS AND NOT CMAKE_CROSSCOMPILING)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  # What dpkg-shlibdeps finds for the binaries' NEEDED entries on Debian 12 (amd64), without
  # versions. A cross build cannot ask dpkg-shlibdeps: the host's dpkg does not know the
  # sysroot's packages.
  set(_depends libc6 libstdc++6 libgcc-s1 libddsc0debian liblcm1 libyaml-cpp0.7
    libspdlog1.10-fmt9 libfmt9 libsystemd0 libopencv-core406 libopencv-imgproc406
    libopencv-imgcodecs406 libopencv-dnn406 libopencv-objdetect406)
  if(LIBCAMERA_FOUND)
    list(APPEND _depends libcamera0.0.3)
  endif()
  if(OPENNI2_FOUND)
    list(APPEND _depends libopenni2-0)
  endif()
  string(JOIN ", " CPACK_DEBIAN_PACKAGE_DEPENDS ${_depends})
endif()
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)  # else cpack asks the host's dpkg
endif()
# Files under /etc are the admin's: dpkg keeps their edits on upgrade (conffiles).
if(SPLATMAP_CONFIG_DIR MATCHES "^/etc/")
  list(TRANSFORM SPLATMAP_CONFFILES PREPEND "${SPLATMAP_CONFIG_DIR}/")
  list(JOIN SPLATMAP_CONFFILES "\n" _conffiles)
  file(WRITE "${PROJECT_BINARY_DIR}/deploy/conffiles" "${_conffiles}\n")
  set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${PROJECT_BINARY_DIR}/deploy/conffiles")
endif()
include(CPack)
