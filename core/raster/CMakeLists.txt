# Differentiable CPU rasterizer (issue 3). The pixel loops are auto-vectorised: -O3 for the
# vectoriser, no errno / trapping semantics so selects and the polynomial exp vectorise, and no
# FP contraction so forward and backward evaluate q and alpha identically on every target.
# No -ffast-math: results stay IEEE and deterministic.
set(_raster_sources
  covariance.cpp
  projection.cpp
  binning.cpp
  rasterize_forward.cpp
  rasterize_backward.cpp
  rasterizer.cpp
  rasterizer_backward.cpp
)
target_sources(splatmap_core PRIVATE ${_raster_sources})
set_source_files_properties(${_raster_sources} TARGET_DIRECTORY splatmap_core PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
