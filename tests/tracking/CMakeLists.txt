splatmap_add_test(NAME splatmap_test_tracking LABEL unit
  SOURCES test_coarse_tracker.cpp test_fine_tracker.cpp
  LIBS splatmap_core splatmap_drivers splatmap_runtime)
