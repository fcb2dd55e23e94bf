# splatmap_drivers: RGB-D sources behind FrameSource (datasets, synthetic scene, cameras).
add_library(splatmap_drivers STATIC
  file_read.cpp
  frame_source.cpp
  source_factory.cpp
)
target_include_directories(splatmap_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_drivers
  PUBLIC splatmap_core
  PRIVATE splatmap_build_flags opencv_imgcodecs yaml-cpp nlohmann_json::nlohmann_json)

foreach(area dataset synthetic camera)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
