#pragma once
// Fine tracking stage, the GS-SLAM method (supplement Algorithm 1): render-and-compare
// refinement of the pose with the rasterizer's analytic pose gradient and Adam.
//   1. "coarse" iterations at half resolution with all Gaussians;
//   2. select reliable Gaussians: those whose centre projects into the frame with a camera depth
//      that agrees with the observed depth there within reliable_depth_eps_m;
//   3. "fine" iterations at full (processing) resolution with the reliable Gaussians only.
// Loss per pixel: weight * (color_weight * |C - C_obs|_1 / 3 + (1 - color_weight) * |D - D_obs|)
// over pixels with valid observed depth and rendered opacity >= min_alpha; pixels whose loss
// exceeds outlier_median_factor x the median loss are ignored (the supplement uses 10x).
// Pose update: T_c_w <- exp(-step) T_c_w, step from Adam on dL/dxi (rasterizer.hpp convention).
// Half-resolution observation: colour 2x2 mean, depth 2x2 mean of the valid samples (invalid
// across depth edges), weight 2x2 min. Deviation from Algorithm 1: the full-resolution phase
// first renders T_w_c_init as well and restarts from it if the half-resolution result renders
// worse (the half-resolution optimum can be off where Gaussians are smaller than a pixel).

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "core/common/status.hpp"
#include "core/frame/processed_frame.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

struct FineTrackerConfig {
  int half_res_iterations = 3;     ///< iterations at half resolution, all Gaussians (>= 0)
  int max_iterations = 6;          ///< iterations at full resolution, reliable Gaussians (>= 0)
  double lr_translation_m = 2e-4;  ///< Adam step for rho, metres (GS-SLAM lr_t)
  double lr_rotation_rad = 5e-4;   ///< Adam step for phi, radians (GS-SLAM lr_q)
  double color_weight = 0.8;       ///< photometric weight; depth gets 1 - this (GS-SLAM 0.8)
  double outlier_median_factor = 10.0;  ///< ignore pixels with loss above this x median
  double reliable_depth_eps_m = 0.05;   ///< reliable Gaussian: |z - D_obs| below this, metres
  double min_alpha = 0.5;               ///< pixels with rendered opacity below this are ignored
  int pixel_stride = 1;                 ///< render every n-th pixel in x and y (>= 1)

  /// Checks the fields; the error names the field (prefix "tracking.fine.") and its bound.
  Status validate() const;
};

struct FineResult {
  SE3 T_w_c;           ///< refined camera-to-world pose (the best-loss iterate)
  int iterations = 0;  ///< iterations run (both phases)
  /// Mean loss at T_w_c_init, at full resolution (at half resolution when the result comes
  /// from that phase: max_iterations == 0 or budget spent there); infinity if nothing rendered.
  double loss_initial = 0.0;
  double loss_final = 0.0;  ///< mean loss of the returned pose (same resolution), or infinity
  int64_t reliable_gaussians = 0;  ///< Gaussians kept for the full-resolution phase
};

class FineTracker {
 public:
  explicit FineTracker(const FineTrackerConfig& config);  // config must validate (checked)

  /// Refines T_w_c_init against `map` using `raster`. Stops after the configured iterations or
  /// when `budget_ms` (> 0) would be exceeded by one more iteration (measured per iteration);
  /// budget_ms <= 0 means no time limit (deterministic). Buffers are reused between calls.
  FineResult refine(raster::Rasterizer& raster, const GaussianMap& map, const ProcessedFrame& frame,
                    const SE3& T_w_c_init, double budget_ms);

 private:
  /// Observed images at one resolution with the cached strided pixel grid.
  struct Level {
    PinholeCamera camera;
    cv::Mat rgb;                     // [H, W] CV_32FC3
    cv::Mat depth_m;                 // [H, W] CV_32FC1, 0 = invalid
    cv::Mat weight;                  // [H, W] CV_32FC1
    std::vector<int32_t> pixel_ids;  // strided grid (all pixels when pixel_stride == 1)
    int grid_width = 0, grid_height = 0;
  };
  struct RunState;  // pose, Adam moments, timing and best iterate of one refine() call

  void make_half_level(const ProcessedFrame& frame);
  void update_grid(Level& level) const;
  void select_reliable(const GaussianMap& map, const SE3& T_c_w);
  double evaluate(raster::Rasterizer& raster, const GaussianMap& map, const Level& level,
                  const SE3& T_c_w, std::span<const int32_t> gaussian_ids, Vector6d* grad);
  struct LossStats {
    double mean = 0.0;       // mean loss of the inlier pixels
    double threshold = 0.0;  // outlier_median_factor x median
    int64_t count = 0;       // inlier pixels
  };
  LossStats pixel_losses(const raster::RenderOutput& out, const Level& level);
  void pixel_gradients(const raster::RenderOutput& out, const Level& level, const LossStats& stats);
  bool run_phase(raster::Rasterizer& raster, const GaussianMap& map, const Level& level,
                 std::span<const int32_t> gaussian_ids, int steps, bool final_eval, RunState& run);
  void run_full_phase(raster::Rasterizer& raster, const GaussianMap& map, const SE3& T_c_w_init,
                      RunState& run);

  FineTrackerConfig config_;
  std::vector<int32_t> reliable_ids_;
  std::vector<float> v_color_, v_depth_, loss_;
  std::vector<float> loss_sorted_;  // scratch of the median (nth_element reorders)
  Level half_, full_;
  raster::RenderGradients grads_;
};

}  // namespace splatmap
