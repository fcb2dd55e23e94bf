splatmap_add_test(NAME test_core LABEL unit
  SOURCES test_se3.cpp test_camera.cpp test_trajectory.cpp test_file_io.cpp test_processed_frame.cpp
          test_skip_policy.cpp
  LIBS splatmap_core splatmap_io)
