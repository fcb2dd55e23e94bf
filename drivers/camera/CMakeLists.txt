# Live camera drivers: pixel conversion, pairing, registration, mode negotiation, config.
# Hardware-free core of the camera drivers (camconv):
target_sources(splatmap_drivers PRIVATE
  pixel_convert.cpp
  frame_pairing.cpp
  depth_registration.cpp
  camera_device.cpp
  camera_config.cpp
)
# V4L2 device, the RGB-D camera source (negotiation, pairing, reconnect) and the spec factory (v4l2):
target_sources(splatmap_drivers PRIVATE
  v4l2_device.cpp
  camera_rgbd_source.cpp
  camera_factory.cpp
)
# SDK adapters (sdk): libcamera colour device and OpenNI2 RGB-D source, built when found. Their
# headers reach only these two files; imported targets' include dirs are SYSTEM (OpenNI.h warns).
if(LIBCAMERA_FOUND)
  target_sources(splatmap_drivers PRIVATE libcamera_device.cpp)
  target_link_libraries(splatmap_drivers PRIVATE PkgConfig::LIBCAMERA)
  target_compile_definitions(splatmap_drivers PUBLIC SPLATMAP_HAVE_LIBCAMERA)
endif()
if(OPENNI2_FOUND)
  target_sources(splatmap_drivers PRIVATE openni2_source.cpp)
  target_link_libraries(splatmap_drivers PRIVATE PkgConfig::OPENNI2)
  target_compile_definitions(splatmap_drivers PUBLIC SPLATMAP_HAVE_OPENNI2)
endif()
