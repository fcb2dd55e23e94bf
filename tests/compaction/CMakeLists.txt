splatmap_add_test(NAME splatmap_test_compaction LABEL unit
  SOURCES test_gaussian_merge.cpp test_spectral_graph.cpp test_compaction.cpp
  LIBS splatmap_core splatmap_drivers splatmap_runtime)
