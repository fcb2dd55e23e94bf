target_sources(splatmap_core PRIVATE
  gaussian_map.cpp
  ply_codec.cpp
  ply_header.cpp
)
