target_sources(splatmap_core PRIVATE
  model_frame.cpp
  coarse_pyramid.cpp
  coarse_residuals.cpp
  coarse_tracker.cpp
  fine_tracker.cpp
  fine_tracker_loss.cpp
  tracker.cpp
)
