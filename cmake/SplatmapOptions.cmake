# Build options shared by every target. Never forces a build type; RelWithDebInfo only when unset.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SPLATMAP_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SPLATMAP_BUILD_TESTS "Build the GoogleTest suites" ON)
set(SPLATMAP_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address;undefined")
option(SPLATMAP_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; adds ASan+UBSan)" OFF)
if(SPLATMAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPLATMAP_FUZZ needs clang (CXX=clang++-14; deploy/fuzz.sh sets it)")
  endif()
  list(APPEND SPLATMAP_SANITIZE address undefined fuzzer-no-link)
  list(REMOVE_DUPLICATES SPLATMAP_SANITIZE)
endif()
set(SPLATMAP_DEBUG_INFO "full" CACHE STRING
    "Debug info of RelWithDebInfo and Debug builds: full (-g) or lines (-g1: line tables, enough for backtraces; compiles about a third faster: CI and the sanitizer trees)")
set_property(CACHE SPLATMAP_DEBUG_INFO PROPERTY STRINGS full lines)
if(NOT SPLATMAP_DEBUG_INFO MATCHES "^(full|lines)$")
  message(FATAL_ERROR "SPLATMAP_DEBUG_INFO must be full or lines, not '${SPLATMAP_DEBUG_INFO}'")
endif()
set(SPLATMAP_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the real RGB-D sequences used by tests (tests skip when absent)")

# Interface target carrying warnings and sanitizer flags; every project target links it.
add_library(splatmap_build_flags INTERFACE)
target_compile_options(splatmap_build_flags INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor>
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
if(SPLATMAP_WERROR)
  target_compile_options(splatmap_build_flags INTERFACE -Werror)
endif()
if(SPLATMAP_DEBUG_INFO STREQUAL "lines")
  # After the build type's -g on the command line, so it wins (gcc and clang).
  target_compile_options(splatmap_build_flags INTERFACE $<$<CONFIG:RelWithDebInfo,Debug>:-g1>)
endif()
if(SPLATMAP_SANITIZE)
  list(JOIN SPLATMAP_SANITIZE "," _splatmap_san)
  target_compile_options(splatmap_build_flags INTERFACE -fsanitize=${_splatmap_san} -fno-omit-frame-pointer)
  target_link_options(splatmap_build_flags INTERFACE -fsanitize=${_splatmap_san})
endif()
