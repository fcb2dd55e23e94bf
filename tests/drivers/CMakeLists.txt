splatmap_add_test(NAME test_drivers LABEL unit
  SOURCES test_image_decode.cpp test_tum_source.cpp test_tum_features.cpp test_replica_source.cpp
          test_paced_source.cpp
  LIBS splatmap_drivers opencv_imgcodecs)

# Real sequences from SPLATMAP_DATA_DIR (skipped when absent).
splatmap_add_test(NAME test_drivers_data LABEL integration
  SOURCES test_dataset_real_data.cpp
  LIBS splatmap_drivers opencv_imgcodecs)
