target_sources(splatmap_core PRIVATE
  covariance_factor.cpp
  gaussian_map.cpp
  map_edit.cpp
  ply_codec.cpp
  ply_header.cpp
)
