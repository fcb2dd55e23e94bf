splatmap_add_test(NAME test_synthetic LABEL unit
  SOURCES test_synthetic_source.cpp test_synthetic_geometry.cpp test_synthetic_motion.cpp
          test_synthetic_noise.cpp
  LIBS splatmap_drivers)
