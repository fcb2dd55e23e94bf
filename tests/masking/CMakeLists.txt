splatmap_add_test(NAME splatmap_test_masking LABEL unit
  SOURCES test_dynamic_masks.cpp test_masking_stages.cpp test_semantic_prior.cpp
  LIBS splatmap_core splatmap_drivers splatmap_runtime)
