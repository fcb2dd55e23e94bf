#pragma once
// Coarse tracking stage: dense Gauss-Newton alignment of the current frame to the map rendered
// at a reference pose (frame-to-model), without re-rendering per step. Residuals, per current
// pixel p with valid depth (projective association into the model render at u = pi(T_m_c p)):
//   geometric   r_g = n_m(u) . (T_m_c p_c - v_m(u))                (point-to-plane, metres)
//   photometric r_p = I_m(u) - I_c(p)                               (intensity)
// with v_m, n_m the model's vertex and normal (normals from rendered depth by central
// differences), weighted by the per-pixel weight mask, robustified with Huber, over an image
// pyramid (coarse to fine). Update: T_m_c <- exp(delta) T_m_c (left perturbation, se3.hpp order).
// Jacobians: d(T p)/d(delta) = [I, -[T p]x]; photometric d pi/dP = [fx/z, 0, -fx x/z^2;
// 0, fy/z, -fy y/z^2] (GS-SLAM supplement Eq. 15 prints -fx x/z in the first row: the square is
// missing there; the derivative of fx x/z by z is -fx x/z^2). The intensity gradient in the
// photometric Jacobian is the mean of the model's at u and the current frame's at p (ESM-style:
// fewer iterations than either alone on the synthetic room).

#include <opencv2/core.hpp>
#include <vector>

#include "core/common/status.hpp"
#include "core/frame/processed_frame.hpp"
#include "core/tracking/model_frame.hpp"

namespace splatmap {

struct CoarseTrackerConfig {
  int pyramid_levels = 3;            ///< levels, each half the previous size (>= 1)
  int max_iterations_per_level = 8;  ///< Gauss-Newton iterations per level (>= 1)
  double geo_sigma_m = 0.01;         ///< geometric residual scale (residual / sigma), metres
  double photo_sigma = 0.05;         ///< photometric residual scale, intensity units
  double photo_weight = 0.5;         ///< weight of the photometric term relative to geometric (>= 0)
  double huber_k = 1.0;              ///< Huber threshold on the scaled residual
  double max_point_distance_m = 0.08;  ///< association rejected beyond this 3D distance, metres
  double max_normal_depth_jump_m = 0.05;  ///< model normals invalid across larger depth jumps, m
  double min_gradient = 0.0;         ///< photometric pixels need |grad I_m| above this (per px)
  double convergence_eps = 1e-4;     ///< stop a level when |delta| (rad / m) is below this
  double lm_lambda = 1e-4;           ///< Levenberg damping added to the diagonal, relative

  /// Checks the fields; the error names the field (prefix "tracking.coarse.") and its bound.
  Status validate() const;
};

struct CoarseResult {
  SE3 T_w_c;                   ///< refined camera-to-world pose
  int iterations = 0;          ///< Gauss-Newton iterations run (all levels)
  /// At level 0: associated (within thresholds) / covered pixels, i.e. over the points that land
  /// on the map's rendered surface: holes of a young map are not outliers.
  double inlier_ratio = 0.0;
  double coverage = 0.0;       ///< at level 0: covered / valid-depth pixels (how much the map sees)
  double overlap = 0.0;        ///< at level 0: associated / valid-depth pixels (= coverage * ratio)
  int num_covered = 0;         ///< covered count at level 0
  double rms_geo_m = 0.0;      ///< RMS point-to-plane residual of the inliers at level 0, metres
  double rms_photo = 0.0;      ///< RMS photometric residual of the inliers at level 0
  int num_inliers = 0;         ///< inlier count at level 0
  bool valid = false;          ///< false if the system was degenerate (too few residuals)
                               ///< (T_w_c is then T_w_c_init)
};

class CoarseTracker {
 public:
  explicit CoarseTracker(const CoarseTrackerConfig& config);  // config must validate (checked)
  ~CoarseTracker();  // out of line: Level is defined in the .cpp
  CoarseTracker(CoarseTracker&&) noexcept;
  CoarseTracker& operator=(CoarseTracker&&) noexcept;

  /// Aligns `frame` (depth, gray, weight are used) to `model`, starting from T_w_c_init.
  /// Buffers are kept between calls (no allocation in steady state at a fixed size).
  CoarseResult track(const ProcessedFrame& frame, const ModelFrame& model, const SE3& T_w_c_init);

  /// Same, with `config_override` for one call (used by recovery with a wider basin).
  CoarseResult track(const ProcessedFrame& frame, const ModelFrame& model, const SE3& T_w_c_init,
                     const CoarseTrackerConfig& config_override);

 private:
  struct Level;  // per-level images of frame and model
  CoarseTrackerConfig config_;
  std::vector<Level> levels_;
};

}  // namespace splatmap
