#pragma once
// New Gaussians from a posed RGB-D frame: one isotropic Gaussian per valid depth pixel on a
// strided grid, at the back-projected point, coloured by the pixel, sized by the local point
// spacing. Used to initialise a map and (issue 4) to expand it where the render leaves holes.

#include <cstdint>

#include "core/frame/rgbd_frame.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap {

struct DepthSeedingConfig {
  int pixel_stride = 8;       ///< sample every n-th pixel in x and y (>= 1)
  double min_depth_m = 0.1;   ///< ignore depth below this, metres
  double max_depth_m = 6.0;   ///< ignore depth beyond this, metres
  double scale_factor = 0.5;  ///< Gaussian std-dev as a fraction of the grid spacing on the surface
  double initial_opacity = 0.9;  ///< opacity of new Gaussians, (0, 1)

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
