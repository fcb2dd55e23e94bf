splatmap_add_test(NAME splatmap_test_camera LABEL unit
  SOURCES
    test_pixel_convert.cpp
    test_frame_pairing.cpp
    test_depth_registration.cpp
    test_camera_config.cpp
    test_camera_source.cpp
    test_sdk_adapters.cpp
  LIBS splatmap_drivers opencv_imgcodecs)
