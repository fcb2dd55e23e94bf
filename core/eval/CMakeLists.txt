# Trajectory (ATE, RPE) and image (PSNR, SSIM) evaluation: pure math on in-memory data.
target_sources(splatmap_core PRIVATE
  association.cpp
  error_stats.cpp
  alignment.cpp
  ate.cpp
  rpe.cpp
  image_metrics.cpp
)
