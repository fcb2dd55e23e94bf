#pragma once
// Deterministic Gaussian scenes for rasterizer tests and benchmarks.

#include <cstdint>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap::test {

struct RasterScene {
  GaussianMap map;
  PinholeCamera camera;
  SE3 T_c_w;
};

/// Pinhole camera of the given size with fx = fy = `fx_px` and the principal point at the centre.
PinholeCamera centered_camera(int width, int height, double fx_px);

struct RandomSceneOptions {
  int num_gaussians = 20;
  int width = 64;            ///< image width, pixels
  int height = 48;           ///< image height, pixels
  double fx_px = 60.0;       ///< focal length, pixels
  double min_depth_m = 1.0;  ///< Gaussian centres lie at camera depths in [min, max]
  double max_depth_m = 4.0;
  double min_scale_m = 0.03;  ///< per-axis standard deviation range, metres (log-uniform)
  double max_scale_m = 0.25;
};

/// N Gaussians in front of a random camera pose: random anisotropic scales, rotations (stored
/// unnormalised), opacities and colours (a few channels below 0, so the colour clamp is active).
RasterScene make_random_scene(const RandomSceneOptions& options, uint32_t seed);

/// Room-like scene: N Gaussians on the walls, floor, ceiling and boxes of a room, all on surfaces
/// the camera sees (so every one is in view, as when rendering a map from a pose inside it),
/// flattened along the surface normal and sized so the typical support radius at 640x480
/// (fx 525) is 1-4 px. Surfaces are 0.5-5 m away; intrinsics scale with the image size.
RasterScene make_room_scene(int num_gaussians, int width, int height, uint32_t seed);

}  // namespace splatmap::test
