cmake_minimum_required(VERSION 3.25)
project(splatmap VERSION 0.1.0 DESCRIPTION "RGB-D Gaussian Splatting SLAM service" LANGUAGES C CXX)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(SplatmapOptions)
include(SplatmapDependencies)

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(idl)
add_subdirectory(service)
include(SplatmapInstall)

if(SPLATMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SPLATMAP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(SplatmapSummary)
