# Oracle self-checks (need only the rasterizer header) and the rasterizer tests against the oracle.
splatmap_add_test(NAME test_raster_reference LABEL unit
  SOURCES test_reference_renderer.cpp ../support/reference_renderer.cpp ../support/raster_scenes.cpp
  LIBS splatmap_core splatmap_runtime)
splatmap_add_test(NAME test_raster LABEL unit
  SOURCES raster_check.cpp test_raster_forward.cpp test_raster_gradients.cpp
    test_raster_subsets.cpp test_raster_stats.cpp test_depth_slope.cpp test_raster_kernels.cpp
    test_raster_surface.cpp
    ../support/reference_renderer.cpp ../support/raster_scenes.cpp
  LIBS splatmap_core splatmap_runtime)
