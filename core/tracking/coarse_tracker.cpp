#include "core/tracking/coarse_tracker.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/check.hpp"
#include "core/tracking/coarse_pyramid.hpp"
#include "core/tracking/coarse_residuals.hpp"

namespace splatmap {

namespace {

// Depths of a 2x2 block are averaged only when they agree within this (else the coarser pixel
// is invalid: no blending across depth edges), metres.
constexpr float kPyramidDepthSpreadM = 0.03f;
// A level stays in the pyramid only while both sides are at least this many pixels.
constexpr int kMinLevelSizePx = 8;
// Fewer residuals than this leave the 6-DoF system unreliable (valid = false).
constexpr int kMinResiduals = 100;
// Absolute floor of the Levenberg damping, for diagonal entries that are (near) zero.
constexpr double kMinDamping = 1e-12;

Status bad(const std::string& field, const std::string& bound, double value) {
  return Error{ErrorCode::kInvalidArgument,
               "tracking.coarse." + field + " must be " + bound + ", got " + std::to_string(value)};
}

coarse::ResidualParams residual_params(const CoarseTrackerConfig& c) {
  coarse::ResidualParams p;
  p.inv_geo_sigma = static_cast<float>(1.0 / c.geo_sigma_m);
  p.inv_photo_sigma = static_cast<float>(1.0 / c.photo_sigma);
  p.photo_weight = static_cast<float>(c.photo_weight);
  p.huber_k = static_cast<float>(c.huber_k);
  p.max_dist2_m2 = static_cast<float>(c.max_point_distance_m * c.max_point_distance_m);
  p.min_gradient2 = static_cast<float>(c.min_gradient * c.min_gradient);
  return p;
}

/// Damped Gauss-Newton step; false when the system is singular or the step not finite.
bool solve_step(const coarse::NormalEquations& eq, double lambda, Vector6d& delta) {
  Eigen::Matrix<double, 6, 6> H = eq.H;
  for (int i = 0; i < 6; ++i) H(i, i) += std::max(lambda * H(i, i), kMinDamping);
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  delta = -ldlt.solve(eq.b);
  return delta.allFinite();
}

}  // namespace

Status CoarseTrackerConfig::validate() const {
  if (pyramid_levels < 1) return bad("pyramid_levels", ">= 1", pyramid_levels);
  if (max_iterations_per_level < 1) {
    return bad("max_iterations_per_level", ">= 1", max_iterations_per_level);
  }
  if (!(geo_sigma_m > 0.0)) return bad("geo_sigma_m", "> 0", geo_sigma_m);
  if (!(photo_sigma > 0.0)) return bad("photo_sigma", "> 0", photo_sigma);
  if (!(photo_weight >= 0.0)) return bad("photo_weight", ">= 0", photo_weight);
  if (!(huber_k > 0.0)) return bad("huber_k", "> 0", huber_k);
  if (!(max_point_distance_m > 0.0)) {
    return bad("max_point_distance_m", "> 0", max_point_distance_m);
  }
  if (!(max_normal_depth_jump_m > 0.0)) {
    return bad("max_normal_depth_jump_m", "> 0", max_normal_depth_jump_m);
  }
  if (!(min_gradient >= 0.0)) return bad("min_gradient", ">= 0", min_gradient);
  if (!(convergence_eps >= 0.0)) return bad("convergence_eps", ">= 0", convergence_eps);
  if (!(lm_lambda >= 0.0)) return bad("lm_lambda", ">= 0", lm_lambda);
  return std::nullopt;
}

struct CoarseTracker::Level {
  int index = 0;  // pyramid level, 0 = processing resolution
  PinholeCamera frame_camera;
  PinholeCamera model_camera;
  cv::Mat frame_gray, frame_depth_m, frame_weight;  // [H, W] levels >= 1 (0 uses the inputs)
  cv::Mat model_gray, model_depth_m;                // [H, W] levels >= 1
  coarse::FramePoints points;                       // valid current-frame points
  std::vector<coarse::GeoTexel> geo;                // [H * W] model vertices and normals
  std::vector<coarse::PhotoTexel> photo;            // [H * W] model intensity and gradient

  coarse::LevelView view() const { return {&points, geo, photo, model_camera}; }

  /// Fills level `l` from the inputs (l == 0) or from the previous level `prev` (l >= 1).
  void build(const ProcessedFrame& frame, const ModelFrame& model, int l, const Level* prev,
             float max_jump_m) {
    index = l;
    frame_camera = frame.camera.scaled(l);
    model_camera = model.camera.scaled(l);
    if (l > 0) {
      coarse::downsample_average(prev->frame_gray_at(frame), frame_gray);
      coarse::downsample_depth(prev->frame_depth_at(frame), kPyramidDepthSpreadM, frame_depth_m);
      coarse::downsample_min(prev->frame_weight_at(frame), frame_weight);
      coarse::downsample_average(prev->model_gray_at(model), model_gray);
      coarse::downsample_depth(prev->model_depth_at(model), kPyramidDepthSpreadM, model_depth_m);
    }
    coarse::collect_frame_points(frame_depth_at(frame), frame_gray_at(frame),
                                 frame_weight_at(frame), frame_camera, points);
    coarse::build_model_maps(model_depth_at(model), model_gray_at(model), model_camera, max_jump_m,
                             geo, photo);
  }

  // This level's images (level 0: the inputs themselves, no copy).
  bool is_base() const { return index == 0; }
  const cv::Mat& frame_gray_at(const ProcessedFrame& f) const {
    return is_base() ? f.gray : frame_gray;
  }
  const cv::Mat& frame_depth_at(const ProcessedFrame& f) const {
    return is_base() ? f.depth_m : frame_depth_m;
  }
  const cv::Mat& frame_weight_at(const ProcessedFrame& f) const {
    return is_base() ? f.weight : frame_weight;
  }
  const cv::Mat& model_gray_at(const ModelFrame& m) const {
    return is_base() ? m.gray : model_gray;
  }
  const cv::Mat& model_depth_at(const ModelFrame& m) const {
    return is_base() ? m.depth_m : model_depth_m;
  }
};

CoarseTracker::CoarseTracker(const CoarseTrackerConfig& config) : config_(config) {
  SPLATMAP_CHECK(!config_.validate(), "CoarseTracker: invalid config");
}
CoarseTracker::~CoarseTracker() = default;
CoarseTracker::CoarseTracker(CoarseTracker&&) noexcept = default;
CoarseTracker& CoarseTracker::operator=(CoarseTracker&&) noexcept = default;

CoarseResult CoarseTracker::track(const ProcessedFrame& frame, const ModelFrame& model,
                                  const SE3& T_w_c_init) {
  return track(frame, model, T_w_c_init, config_);
}

namespace {

/// Number of pyramid levels usable for both images (each side >= kMinLevelSizePx).
int usable_levels(const PinholeCamera& a, const PinholeCamera& b, int wanted) {
  int n = 1;
  while (n < wanted) {
    const int s = std::min({a.width, a.height, b.width, b.height}) >> n;
    if (s < kMinLevelSizePx) break;
    ++n;
  }
  return n;
}

struct LevelOutcome {
  bool solved = false;      // the last system had enough residuals and a finite step
  bool converged = false;   // stopped on |delta| < convergence_eps
  coarse::Quality quality;  // statistics at the last linearisation point
};

/// Gauss-Newton iterations on one level, updating T_m_c <- exp(delta) T_m_c; with
/// `want_quality` the statistics of each linearisation point are kept.
LevelOutcome optimize_level(const coarse::LevelView& view, const coarse::ResidualParams& params,
                            const CoarseTrackerConfig& config, bool want_quality, SE3& T_m_c,
                            int& iterations) {
  LevelOutcome out;
  coarse::NormalEquations eq;
  Vector6d delta;
  for (int it = 0; it < config.max_iterations_per_level; ++it) {
    coarse::linearize(view, T_m_c, params, eq, want_quality ? &out.quality : nullptr);
    ++iterations;
    out.solved = eq.num_residuals >= kMinResiduals && solve_step(eq, config.lm_lambda, delta);
    if (!out.solved) break;
    T_m_c = SE3::exp(delta) * T_m_c;
    if (delta.norm() < config.convergence_eps) {
      out.converged = true;
      break;
    }
  }
  return out;
}

}  // namespace

CoarseResult CoarseTracker::track(const ProcessedFrame& frame, const ModelFrame& model,
                                  const SE3& T_w_c_init, const CoarseTrackerConfig& config) {
  SPLATMAP_CHECK(!config.validate(), "CoarseTracker::track: invalid config override");
  const auto is_image = [](const cv::Mat& m, const PinholeCamera& c) {
    return m.type() == CV_32FC1 && m.cols == c.width && m.rows == c.height;
  };
  SPLATMAP_CHECK(is_image(frame.depth_m, frame.camera) && is_image(frame.gray, frame.camera) &&
                     is_image(frame.weight, frame.camera),
                 "CoarseTracker::track: frame images must be CV_32FC1 at the camera's size");
  SPLATMAP_CHECK(is_image(model.depth_m, model.camera) && is_image(model.gray, model.camera),
                 "CoarseTracker::track: model images must be CV_32FC1 at the camera's size");
  const int num_levels = usable_levels(frame.camera, model.camera, config.pyramid_levels);
  if (static_cast<int>(levels_.size()) < num_levels) levels_.resize(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    levels_[l].build(frame, model, l, l > 0 ? &levels_[l - 1] : nullptr,
                     static_cast<float>(config.max_normal_depth_jump_m));
  }

  const coarse::ResidualParams params = residual_params(config);
  CoarseResult result;
  SE3 T_m_c = model.T_w_m.inverse() * T_w_c_init;
  LevelOutcome outcome;
  for (int l = num_levels - 1; l >= 0; --l) {
    outcome = optimize_level(levels_[l].view(), params, config, l == 0, T_m_c, result.iterations);
  }
  // Statistics at the final pose: when level 0 converged, its last linearisation point is within
  // convergence_eps of it (the pass is not repeated); otherwise they are evaluated there.
  const coarse::Quality q = outcome.converged
                                ? outcome.quality
                                : coarse::evaluate_quality(levels_[0].view(), T_m_c, params);
  result.num_inliers = q.num_inliers;
  result.num_covered = q.num_covered;
  result.coverage = q.num_points > 0 ? static_cast<double>(q.num_covered) / q.num_points : 0.0;
  result.inlier_ratio =
      q.num_covered > 0 ? static_cast<double>(q.num_inliers) / q.num_covered : 0.0;
  result.overlap = q.num_points > 0 ? static_cast<double>(q.num_inliers) / q.num_points : 0.0;
  result.rms_geo_m = q.num_geo > 0 ? std::sqrt(q.sum_geo2_m2 / q.num_geo) : 0.0;
  result.rms_photo = q.num_photo > 0 ? std::sqrt(q.sum_photo2 / q.num_photo) : 0.0;
  result.valid = outcome.solved && q.num_inliers >= kMinResiduals;
  result.T_w_c = result.valid ? model.T_w_m * T_m_c : T_w_c_init;
  return result;
}

}  // namespace splatmap
