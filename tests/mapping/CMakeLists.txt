splatmap_add_test(NAME splatmap_test_mapping LABEL unit
  SOURCES test_mapper.cpp test_mapping_ops.cpp test_missing_depth.cpp test_seed_fidelity.cpp
  LIBS splatmap_core splatmap_drivers splatmap_runtime)
