# One GoogleTest executable per area, registered with CTest; labels: unit, integration, bus, slow.
add_library(splatmap_test_support INTERFACE)
target_include_directories(splatmap_test_support INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(splatmap_test_support INTERFACE
  SPLATMAP_DATA_DIR="${SPLATMAP_DATA_DIR}"
  SPLATMAP_PYTHON="${SPLATMAP_PYTHON}"
  SPLATMAP_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# Sanitizer builds run tens of times slower: their tests wait longer (tests/support/time_scale.hpp).
if(SPLATMAP_SANITIZE)
  target_compile_definitions(splatmap_test_support INTERFACE SPLATMAP_TEST_TIME_SCALE_DEFAULT=10)
endif()
target_link_libraries(splatmap_test_support INTERFACE GTest::gtest GTest::gtest_main splatmap_build_flags)

# splatmap_add_test(NAME name LABEL label SOURCES a.cpp ... LIBS lib ...)
function(splatmap_add_test)
  cmake_parse_arguments(T "" "NAME;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE splatmap_test_support ${T_LIBS})
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(area core eval map drivers synthetic camera service raster tracking mapping compaction masking pipeline bus lcm daemon
    splatmapd interop deploy bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
