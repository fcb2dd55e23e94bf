target_sources(splatmap_core PRIVATE
  compaction.cpp
  gaussian_merge.cpp
  spectral_graph.cpp
)
