target_sources(splatmap_core PRIVATE
  depth_seeding.cpp
  gaussian_adam.cpp
  map_expansion.cpp
  map_pruning.cpp
  mapper.cpp
  mapper_edits.cpp
  mapper_config.cpp
  mapping_loss.cpp
)
