# The embedded synthetic RGB-D source: procedural textured room, ray-cast, with ground truth.
target_sources(splatmap_drivers PRIVATE
  synthetic_config.cpp
  texture.cpp
  material_patterns.cpp
  materials.cpp
  scene.cpp
  motion.cpp
  ray_caster.cpp
  sensor_noise.cpp
  synthetic_source.cpp
)
