#pragma once
// New Gaussians from a posed RGB-D frame: one Gaussian per valid depth pixel on a strided grid,
// at the back-projected point, coloured by the pixel. Used to initialise a map and to expand it
// where the render leaves holes.
//
// Footprint that tiles the pixel grid (surfels): with P(u, v) the back-projected surface and
// t_u = dP/du, t_v = dP/dv its tangents per pixel (central differences of the depth at +-stride
// pixels, one-sided across a depth edge, fronto-parallel where neither side is on the surface),
//   Sigma_c = sigma_px^2 (t_u t_u^T + t_v t_v^T) + sigma_n^2 n n^T,  n = t_u x t_v / |.|,
// sigma_px = scale_factor * stride. Since the projection's Jacobian maps t_u, t_v to the pixel
// axes, every seed projects to an isotropic sigma_px image Gaussian whatever the surface's slant,
// so neighbouring seeds cover the image without holes (complete coverage for scale_factor
// >= ~0.4 at opacity 0.9). sigma_n = thickness_ratio * sigma_px * z / f keeps it a flat disc on
// the surface. Slopes are capped at max_slope (|dz/du| <= max_slope * z / f) so a grazing
// surface does not get a huge Gaussian.

#include <cstdint>

#include "core/frame/rgbd_frame.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap {

struct DepthSeedingConfig {
  int pixel_stride = 8;       ///< sample every n-th pixel in x and y (>= 1)
  double min_depth_m = 0.1;   ///< ignore depth below this, metres
  double max_depth_m = 6.0;   ///< ignore depth beyond this, metres
  double scale_factor = 0.5;  ///< in-plane std-dev as a fraction of the grid spacing, on the image
  double initial_opacity = 0.9;  ///< opacity of new Gaussians, (0, 1)
  bool surfels = true;  ///< oriented flat seeds from depth tangents; false = isotropic spheres
  double thickness_ratio = 0.1;  ///< surfel std-dev along the normal / in-plane std-dev, (0, 1]
  double edge_jump = 0.05;       ///< a neighbour is across a depth edge beyond this relative jump
  double max_slope = 3.0;        ///< cap on |dz/du| in units of z / f (~72 deg from frontal)

  /// Checks the fields; the error names the field and its bound.
  Status validate() const;
};

/// Appends Gaussians for `frame` seen from `T_w_c` to `map`. Pixels with a non-zero frame.mask
/// (dynamic objects) or where `skip` (optional [H, W] CV_8UC1, non-zero = skip) is set are left
/// out. `frame_index` goes into the created_frame statistic. Returns the number added.
int64_t seed_gaussians_from_depth(const RgbdFrame& frame, const SE3& T_w_c,
                                  const DepthSeedingConfig& config, int64_t frame_index,
                                  GaussianMap& map, const cv::Mat& skip = cv::Mat());

}  // namespace splatmap
