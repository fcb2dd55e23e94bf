target_sources(splatmap_core PRIVATE
  dynamic_masks.cpp
  keyframe_history.cpp
  masking_config.cpp
  semantic_prior.cpp
)
target_link_libraries(splatmap_core PUBLIC opencv_dnn opencv_objdetect)
