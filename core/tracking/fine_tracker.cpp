#include "core/tracking/fine_tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "core/common/check.hpp"
#include "core/common/timing.hpp"
#include "core/geometry/pose_adam.hpp"

namespace splatmap {

namespace {

/// Loss reported when no render ran or no pixel was usable.
constexpr double kNoLoss = std::numeric_limits<double>::infinity();

using Clock = SteadyClock;

Status bad(const std::string& field, const std::string& bound, double got) {
  return Error{ErrorCode::kInvalidArgument,
               "tracking.fine." + field + " must be " + bound + ", got " + std::to_string(got)};
}

}  // namespace

Status FineTrackerConfig::validate() const {
  if (half_res_iterations < 0) return bad("half_res_iterations", ">= 0", half_res_iterations);
  if (max_iterations < 0) return bad("max_iterations", ">= 0", max_iterations);
  if (!(lr_translation_m > 0.0) || !std::isfinite(lr_translation_m)) {
    return bad("lr_translation_m", "finite and > 0", lr_translation_m);
  }
  if (!(lr_rotation_rad > 0.0) || !std::isfinite(lr_rotation_rad)) {
    return bad("lr_rotation_rad", "finite and > 0", lr_rotation_rad);
  }
  if (!(color_weight >= 0.0 && color_weight <= 1.0)) {
    return bad("color_weight", "in [0, 1]", color_weight);
  }
  if (!(outlier_median_factor >= 1.0)) {
    return bad("outlier_median_factor", ">= 1", outlier_median_factor);
  }
  if (!(reliable_depth_eps_m > 0.0)) {
    return bad("reliable_depth_eps_m", "> 0", reliable_depth_eps_m);
  }
  if (!(min_alpha > 0.0 && min_alpha <= 1.0)) return bad("min_alpha", "in (0, 1]", min_alpha);
  if (pixel_stride < 1) return bad("pixel_stride", ">= 1", pixel_stride);
  return std::nullopt;
}

/// Best iterate and timing of one phase (one resolution).
struct PhaseRecord {
  int renders = 0;
  double render_ms_sum = 0.0;
  double first_loss = kNoLoss;
  double best_loss = kNoLoss;
  SE3 best_T_c_w;
};

struct FineTracker::RunState {
  RunState(double budget, const SE3& T_c_w_init, const FineTrackerConfig& config)
      : budget_ms(budget), T_c_w(T_c_w_init) {
    lr << Eigen::Vector3d::Constant(config.lr_translation_m),
        Eigen::Vector3d::Constant(config.lr_rotation_rad);
    phase.best_T_c_w = T_c_w_init;
  }

  Clock::time_point start = Clock::now();
  double budget_ms;
  SE3 T_c_w;  // current iterate
  Vector6d lr;
  PoseAdam adam;
  int iterations = 0;
  PhaseRecord phase, previous;
  double first_estimate_ms = 0.0;     // cost guess for the phase's first render
  std::optional<SE3> fallback_T_c_w;  // restart pose if the next render is worse than the best

  /// True if one more render (mean of the phase so far, else the estimate) fits the budget.
  bool allows_another() const {
    if (budget_ms <= 0.0) return true;
    const double next_ms =
        phase.renders > 0 ? phase.render_ms_sum / phase.renders : first_estimate_ms;
    return ms_since(start) + next_ms <= budget_ms;
  }
  /// Starts a phase whose renders cost about `cost_ratio` times the previous phase's.
  void begin_phase(double cost_ratio) {
    if (phase.renders > 0) {
      first_estimate_ms = phase.render_ms_sum / phase.renders * cost_ratio;
      previous = phase;
    }
    phase = PhaseRecord{};
    phase.best_T_c_w = T_c_w;
  }
  /// Loss of the current iterate T_c_w.
  void record_loss(double loss) {
    if (phase.renders == 0) phase.first_loss = loss;
    if (loss < phase.best_loss) {
      phase.best_loss = loss;
      phase.best_T_c_w = T_c_w;
    }
  }
  void record_time(Clock::time_point t0) {
    phase.render_ms_sum += ms_since(t0);
    ++phase.renders;
  }
};

FineTracker::FineTracker(const FineTrackerConfig& config) : config_(config) {
  SPLATMAP_CHECK(!config.validate().has_value(), "FineTrackerConfig does not validate");
}

double FineTracker::evaluate(raster::Rasterizer& raster, const GaussianMap& map, const Level& level,
                             const SE3& T_c_w, std::span<const int32_t> gaussian_ids,
                             Vector6d* grad) {
  raster::RenderView view;
  view.camera = level.camera;
  view.T_c_w = T_c_w;
  raster::RenderSubset subset;
  subset.gaussian_ids = gaussian_ids;
  if (config_.pixel_stride > 1) subset.pixel_ids = level.pixel_ids;
  const raster::RenderOutput& out = raster.forward(map, view, subset);
  const LossStats stats = pixel_losses(out, level);
  if (grad == nullptr) return stats.mean;
  grad->setZero();
  if (stats.count == 0) return stats.mean;
  pixel_gradients(out, level, stats);
  raster::RenderGradInput grad_in;
  grad_in.v_color = v_color_.data();
  grad_in.v_depth = v_depth_.data();
  raster.backward(grad_in, grads_, /*want_gaussians=*/false, /*want_pose=*/true);
  *grad = grads_.v_pose;
  return stats.mean;
}

bool FineTracker::run_phase(raster::Rasterizer& raster, const GaussianMap& map, const Level& level,
                            std::span<const int32_t> gaussian_ids, int steps, bool final_eval,
                            RunState& run) {
  int done = 0;
  bool evaluated_last = !final_eval;
  while (done < steps || !evaluated_last) {
    if (!run.allows_another()) return false;
    const Clock::time_point t0 = Clock::now();
    const bool step = done < steps;
    const double best_before = run.phase.best_loss;
    Vector6d grad;
    const double loss =
        evaluate(raster, map, level, run.T_c_w, gaussian_ids, step ? &grad : nullptr);
    run.record_loss(loss);
    if (run.fallback_T_c_w && loss > best_before) {
      // The half-resolution phase ended worse than the initial pose: restart from that.
      run.T_c_w = *run.fallback_T_c_w;
      run.adam.reset();
    } else if (step) {
      run.T_c_w = SE3::exp(-run.adam.step(grad, run.lr)) * run.T_c_w;
      ++done;
      ++run.iterations;
    } else {
      evaluated_last = true;
    }
    run.fallback_T_c_w.reset();
    run.record_time(t0);
  }
  return true;
}

void FineTracker::run_full_phase(raster::Rasterizer& raster, const GaussianMap& map,
                                 const SE3& T_c_w_init, RunState& run) {
  // First full-resolution render estimated from the half-resolution ones: cost grows with the
  // pixel count less than linearly (per-Gaussian work does not); measured full / half ratios on
  // the synthetic room are 1.2 - 2.6 for 4x the pixels, so sqrt(pixel ratio).
  const double pixel_ratio = static_cast<double>(full_.pixel_ids.size()) /
                             static_cast<double>(std::max<size_t>(half_.pixel_ids.size(), 1));
  run.begin_phase(std::sqrt(pixel_ratio));
  if (run.previous.renders > 0) {
    // The half-resolution optimum can lie off the full-resolution one (there Gaussians are
    // smaller than a pixel and the front-most of each 2x2 group dominates), so the initial pose
    // competes at full resolution too: rendered first, it is the restart pose if the
    // half-resolution result renders worse.
    if (!run.allows_another()) return;
    const Clock::time_point t0 = Clock::now();
    const SE3 T_c_w_half = run.T_c_w;
    run.T_c_w = T_c_w_init;
    run.record_loss(evaluate(raster, map, full_, T_c_w_init, reliable_ids_, nullptr));
    run.record_time(t0);
    run.T_c_w = T_c_w_half;
    run.fallback_T_c_w = T_c_w_init;
  }
  run_phase(raster, map, full_, reliable_ids_, config_.max_iterations, /*final_eval=*/true, run);
}

FineResult FineTracker::refine(raster::Rasterizer& raster, const GaussianMap& map,
                               const ProcessedFrame& frame, const SE3& T_w_c_init,
                               double budget_ms) {
  SPLATMAP_CHECK(frame.rgb.type() == CV_32FC3 && frame.depth_m.type() == CV_32FC1 &&
                     frame.weight.type() == CV_32FC1 && frame.rgb.isContinuous() &&
                     frame.depth_m.isContinuous() && frame.weight.isContinuous(),
                 "FineTracker::refine: frame buffers must be continuous CV_32F");
  RunState run(budget_ms, T_w_c_init.inverse(), config_);
  full_.camera = frame.camera;
  full_.rgb = frame.rgb;  // shallow views, valid for this call
  full_.depth_m = frame.depth_m;
  full_.weight = frame.weight;
  update_grid(full_);
  FineResult result;
  result.T_w_c = T_w_c_init;
  result.loss_initial = result.loss_final = kNoLoss;
  if (map.empty()) return result;

  const bool full_phase = config_.max_iterations > 0;
  bool in_budget = true;
  if (config_.half_res_iterations > 0) {
    make_half_level(frame);
    update_grid(half_);
    in_budget = run_phase(raster, map, half_, {}, config_.half_res_iterations,
                          /*final_eval=*/!full_phase, run);
  }
  if (full_phase && in_budget) {
    select_reliable(map, run.T_c_w);
    result.reliable_gaussians = static_cast<int64_t>(reliable_ids_.size());
    // An empty subset would mean "all Gaussians": no full-resolution phase then.
    if (!reliable_ids_.empty()) run_full_phase(raster, map, T_w_c_init.inverse(), run);
  }
  // The last phase that rendered gives the result (losses of different phases don't compare).
  const PhaseRecord& record = run.phase.renders > 0 ? run.phase : run.previous;
  if (record.renders > 0) {
    result.T_w_c = record.best_T_c_w.inverse();
    result.loss_initial = record.first_loss;
    result.loss_final = record.best_loss;
  }
  result.iterations = run.iterations;
  return result;
}

}  // namespace splatmap
