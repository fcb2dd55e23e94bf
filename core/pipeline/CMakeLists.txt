target_sources(splatmap_core PRIVATE
  keyframe_selector.cpp
  slam_pipeline.cpp
)
