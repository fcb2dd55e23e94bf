#pragma once
// Slow, obviously correct reference of the rasterizer forward pass (the oracle for
// core/raster/rasterizer.hpp), written in double from the definitions in that header's top
// comment (and Blend's, for config.blend): per pixel, every Gaussian in (depth, index) order, no
// tiles, no shortcuts beyond an exact pre-test. Parameters are double arrays so finite differences can perturb them in double.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap::test {

/// Gaussian parameters in double, same layout as GaussianMap (SH degree 0 only).
struct RefGaussians {
  std::vector<double> means;           // [N, 3]
  std::vector<double> log_scales;      // [N, 3]
  std::vector<double> quats;           // [N, 4] (w, x, y, z), need not be unit
  std::vector<double> opacity_logits;  // [N]
  std::vector<double> sh_dc;           // [N, 3]

  size_t size() const { return opacity_logits.size(); }
  static RefGaussians from_map(const GaussianMap& map);
};

/// Camera (no distortion), pose and background of a reference render.
struct RefView {
  PinholeCamera camera;
  SE3 T_c_w;
  Eigen::Vector3d background = Eigen::Vector3d::Zero();
};

/// Subsets as in raster::RenderSubset; empty means "all".
struct RefSubset {
  std::vector<int32_t> gaussian_ids;
  std::vector<int32_t> pixel_ids;
};

/// One Gaussian after projection; valid == false if culled (near plane, opacity, subset).
struct RefProjected {
  bool valid = false;
  Eigen::Vector2d mean2d = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov2d = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d conic = Eigen::Matrix2d::Zero();
  double depth_m = 0.0;
  Eigen::Vector2d depth_slope = Eigen::Vector2d::Zero();  ///< per-pixel depth z + g . (u - mean)
  double opacity = 0.0;
  Eigen::Vector3d color = Eigen::Vector3d::Zero();
  double radius_px = 0.0;   ///< semi-major axis of the support ellipse alpha >= alpha_min
  uint32_t kink_flags = 0;  ///< which clamps are active (frustum x/y, colour r/g/b, slope)
};

struct RefOutput {
  int width = 0;
  int height = 0;
  std::vector<double> color;                ///< [H, W, 3] including background
  std::vector<double> depth;                ///< [H, W]
  std::vector<double> alpha;                ///< [H, W] 1 - T_final
  std::vector<double> final_transmittance;  ///< [H, W]
  std::vector<uint8_t> rendered;            ///< [H, W] 1 where the pixel was rendered
  /// [H, W] 1 where a discrete decision (support cutoff, early stop, depth order) lies so close
  /// to its threshold that a float implementation may legitimately decide the other way.
  std::vector<uint8_t> ambiguous;
  std::vector<uint8_t> visible;      ///< [N] contributed to at least one pixel
  std::vector<double> contribution;  ///< [N] sum over pixels of alpha * T
  std::vector<double> radius_px;     ///< [N] support ellipse radius, 0 if culled
  /// Hash of every discrete decision (which pairs touch, clamps, stops): finite differences are
  /// only valid where it does not change.
  uint64_t decision_hash = 0;
};

/// Projects Gaussian i per the header definitions.
RefProjected reference_project(const RefGaussians& g, size_t i, const RefView& view,
                               const raster::RasterConfig& config);

/// Renders per pixel, per Gaussian. Pixels outside subset.pixel_ids stay zero.
RefOutput reference_render(const RefGaussians& g, const RefView& view,
                           const raster::RasterConfig& config, const RefSubset& subset = {});

}  // namespace splatmap::test
