# Dataset folders as FrameSources (TUM layout, Replica/NICE-SLAM) and real-time pacing.
target_sources(splatmap_drivers PRIVATE
  image_decode.cpp
  tum_camera.cpp
  tum_index.cpp
  tum_source.cpp
  replica_source.cpp
  paced_source.cpp
)
