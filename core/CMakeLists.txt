# splatmap_core: pure computation (no file, device or bus I/O; no logging; no threads of its own).
add_library(splatmap_core STATIC
  common/status.cpp
  geometry/se3.cpp
  geometry/camera.cpp
  frame/rgbd_frame.cpp
  frame/processed_frame.cpp
  trajectory/trajectory.cpp
)
target_include_directories(splatmap_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(splatmap_core
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc Threads::Threads
  PRIVATE splatmap_build_flags)

# Each area adds its sources with target_sources() in its own folder.
foreach(area map eval compaction masking mapping raster tracking pipeline)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
