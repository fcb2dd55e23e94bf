target_sources(splatmap_core PRIVATE
  compaction.cpp
  masc_grouping.cpp
  gaussian_merge.cpp
  spectral_graph.cpp
)
