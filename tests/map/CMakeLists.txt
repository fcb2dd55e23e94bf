splatmap_add_test(NAME test_map LABEL unit
  SOURCES test_gaussian_map.cpp test_covariance_factor.cpp test_ply_codec.cpp test_ply_malformed.cpp test_ply_interop.cpp
  LIBS splatmap_core splatmap_io)
