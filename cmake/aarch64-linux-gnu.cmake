# Cross toolchain for Debian 12 arm64 (deploy/cross-aarch64.sh): Debian's aarch64-linux-gnu gcc
# (crossbuild-essential-arm64) against an arm64 sysroot extracted by mmdebstrap. Host tools
# (idlc, lcm-gen, python) come from the host; libraries, headers and CMake packages from the
# sysroot. Tests run through qemu-user (CMAKE_CROSSCOMPILING_EMULATOR; QEMU_LD_PREFIX for the
# child processes tests start).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# GCC notes every std::pair<double, double> argument whose AAPCS64 passing changed in GCC 10.1;
# everything here is built by one compiler.
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")
if(NOT SPLATMAP_SYSROOT)
  set(SPLATMAP_SYSROOT "$ENV{SPLATMAP_SYSROOT}")
endif()
# try_compile projects read this file again without the cache: they get it from the environment.
set(ENV{SPLATMAP_SYSROOT} "${SPLATMAP_SYSROOT}")
if(NOT IS_DIRECTORY "${SPLATMAP_SYSROOT}/usr/lib/aarch64-linux-gnu")
  message(FATAL_ERROR "SPLATMAP_SYSROOT='${SPLATMAP_SYSROOT}' is not an arm64 sysroot "
                      "(deploy/cross-aarch64.sh makes one)")
endif()
set(CMAKE_SYSROOT "${SPLATMAP_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH "${SPLATMAP_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L "${SPLATMAP_SYSROOT}")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${SPLATMAP_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR}
    "${SPLATMAP_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${SPLATMAP_SYSROOT}/usr/share/pkgconfig")
