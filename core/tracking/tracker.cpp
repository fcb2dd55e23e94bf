#include "core/tracking/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/common/timing.hpp"

namespace splatmap {
namespace {

using Clock = SteadyClock;

/// The constant-velocity model extrapolates at most this many previous intervals (frame gaps).
constexpr double kMaxVelocityExtrapolation = 3.0;

/// Translation plus a rotation term (1 rad ~ kRotationDistanceM metres) for nearest keyframes.
constexpr double kRotationDistanceM = 0.5;

/// The coarse stage's part of the tracking quality.
void set_coarse_quality(const CoarseResult& r, int iterations, TrackingQuality& q) {
  q.inlier_ratio = r.inlier_ratio;
  q.coverage = r.coverage;
  q.overlap = r.overlap;
  q.rms_geo_m = r.rms_geo_m;
  q.rms_photo = r.rms_photo;
  q.coarse_iterations = iterations;
}

double pose_distance(const SE3& a, const SE3& b) {
  const SE3 d = a.inverse() * b;
  return d.translation().norm() + kRotationDistanceM * d.angle();
}

}  // namespace

const char* tracking_state_name(TrackingState state) {
  switch (state) {
    case TrackingState::kInitializing:
      return "initializing";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kLost:
      return "lost";
    case TrackingState::kRecovered:
      return "recovered";
    case TrackingState::kNewSegment:
      return "new_segment";
  }
  return "unknown";
}

Status TrackerConfig::validate() const {
  if (auto e = coarse.validate()) return e;
  if (auto e = fine.validate()) return e;
  auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, m}; };
  if (surface_model_max_steps < 0) return bad("tracking.surface_model_max_steps must be >= 0");
  if (!(model_min_alpha > 0.0 && model_min_alpha < 1.0)) {
    return bad("tracking.model_min_alpha must be in (0, 1)");
  }
  if (!(lost_min_inlier_ratio >= 0.0 && lost_min_inlier_ratio < 1.0)) {
    return bad("tracking.lost_min_inlier_ratio must be in [0, 1)");
  }
  if (!(lost_min_coverage >= 0.0 && lost_min_coverage < 1.0)) {
    return bad("tracking.lost_min_coverage must be in [0, 1)");
  }
  if (!(lost_max_rms_geo_m > 0.0)) return bad("tracking.lost_max_rms_geo_m must be > 0");
  if (!(lost_max_jump_m > 0.0)) return bad("tracking.lost_max_jump_m must be > 0");
  if (!(lost_max_jump_deg > 0.0 && lost_max_jump_deg <= 180.0)) {
    return bad("tracking.lost_max_jump_deg must be in (0, 180]");
  }
  if (recovery_keyframes < 1) {
    return bad("tracking.recovery_keyframes must be >= 1, got " +
               std::to_string(recovery_keyframes));
  }
  if (!(recovery_budget_ms >= 0.0 && std::isfinite(recovery_budget_ms))) {
    return bad("tracking.recovery_budget_ms must be finite and >= 0");
  }
  if (!(recovery_min_inlier_ratio >= 0.0 && recovery_min_inlier_ratio < 1.0)) {
    return bad("tracking.recovery_min_inlier_ratio must be in [0, 1)");
  }
  if (!(recovery_min_coverage >= 0.0 && recovery_min_coverage < 1.0)) {
    return bad("tracking.recovery_min_coverage must be in [0, 1)");
  }
  if (!(reinit_after_s > 0.0 && std::isfinite(reinit_after_s))) {
    return bad("tracking.reinit_after_s must be finite and > 0");
  }
  if (!(recovery_max_point_distance_m > 0.0)) {
    return bad("tracking.recovery_max_point_distance_m must be > 0");
  }
  if (recovery_pyramid_levels < 1) return bad("tracking.recovery_pyramid_levels must be >= 1");
  if (!std::isfinite(budget_ms)) return bad("tracking.budget_ms must be finite");
  return std::nullopt;
}

Tracker::Tracker(const TrackerConfig& config, const raster::RasterConfig& raster,
                 Executor& executor)
    : config_(config), raster_(raster, executor), coarse_(config.coarse), fine_(config.fine) {
  SPLATMAP_CHECK(!config.validate(), "Tracker: invalid config");
}

Tracker::~Tracker() = default;

void Tracker::reset(const SE3& T_w_c, double t_s) {
  T_w_prev_ = T_w_c;
  T_prev_prev_ = T_w_c;
  t_prev_s_ = t_s;
  dt_prev_s_ = 0.0;
  lost_ = false;
  recovery_cursor_ = 0;
}

SE3 Tracker::predict(double t_s) const {
  if (lost_ || dt_prev_s_ <= 0.0) return T_w_prev_;
  const double ratio = std::clamp((t_s - t_prev_s_) / dt_prev_s_, 0.0, kMaxVelocityExtrapolation);
  const Vector6d step = (T_prev_prev_.inverse() * T_w_prev_).log() * ratio;
  return T_w_prev_ * SE3::exp(step);
}

void Tracker::accept(const SE3& T_w_c, double t_s) {
  T_prev_prev_ = T_w_prev_;
  dt_prev_s_ = t_s - t_prev_s_;
  T_w_prev_ = T_w_c;
  t_prev_s_ = t_s;
}

bool Tracker::quality_ok(const CoarseResult& r, const SE3& prediction, bool relocalising) const {
  if (!r.valid) return false;
  if (r.inlier_ratio < config_.lost_min_inlier_ratio) return false;
  if (r.coverage < config_.lost_min_coverage) return false;
  if (relocalising && (r.inlier_ratio < config_.recovery_min_inlier_ratio ||
                       r.coverage < config_.recovery_min_coverage)) {
    return false;
  }
  if (r.rms_geo_m > config_.lost_max_rms_geo_m) return false;
  const SE3 jump = prediction.inverse() * r.T_w_c;
  return jump.translation().norm() <= config_.lost_max_jump_m &&
         jump.angle() <= config_.lost_max_jump_deg * std::numbers::pi / 180.0;
}

raster::Blend tracking_model_blend(const GaussianMap& map, std::span<const int32_t> ids,
                                   int max_steps) {
  // Composited, overlapping seeds of a slanted surface show the texture shifted toward its near
  // side (up to half a seed spacing), a view-dependent distortion that biases tracking; the
  // optimiser fits colours that undo it under compositing. So the model is the surface blend
  // while most Gaussians are (nearly) unoptimised seeds, and composited once they are fit.
  if (max_steps <= 0 || map.empty()) return raster::Blend::kComposite;
  const std::vector<uint32_t>& steps = map.stats().optimised_steps;
  const size_t n = ids.empty() ? map.size() : ids.size();
  size_t fresh = 0;
  for (size_t i = 0; i < n; ++i) {
    const size_t g = ids.empty() ? i : static_cast<size_t>(ids[i]);
    fresh += steps[g] < static_cast<uint32_t>(max_steps) ? 1 : 0;
  }
  return 2 * fresh >= n ? raster::Blend::kSurface : raster::Blend::kComposite;
}

void Tracker::render_model(const GaussianMap& map, const PinholeCamera& camera, const SE3& T_w_m) {
  raster::RenderView view;
  view.camera = camera;
  view.T_c_w = T_w_m.inverse();
  // Gaussians at a guessed depth (holes without observed depth) carry colour, not geometry.
  const std::vector<uint8_t>& guessed = map.stats().depth_guessed;
  raster::RenderSubset subset;
  if (std::find(guessed.begin(), guessed.end(), uint8_t{1}) != guessed.end()) {
    model_ids_.clear();
    for (size_t i = 0; i < guessed.size(); ++i) {
      if (guessed[i] == 0) model_ids_.push_back(static_cast<int32_t>(i));
    }
    subset.gaussian_ids = model_ids_;
  }
  raster_.set_blend(
      tracking_model_blend(map, subset.gaussian_ids, config_.surface_model_max_steps));
  const raster::RenderOutput& out = raster_.forward(map, view, subset);
  make_model_frame(out, camera, T_w_m, static_cast<float>(config_.model_min_alpha), model_);
}

TrackingResult Tracker::track(const ProcessedFrame& frame, const GaussianMap& map,
                              std::span<const SE3> keyframe_poses) {
  const auto t0 = Clock::now();
  TrackingResult out;
  const SE3 prediction = predict(frame.t_s);
  out.T_w_c = prediction;
  out.T_w_predicted = prediction;
  if (lost_) {
    if (relocalise(frame, map, keyframe_poses, &recovery_cursor_, out)) {
      lost_ = false;
      recovery_cursor_ = 0;
      dt_prev_s_ = 0.0;  // no velocity across a gap
      accept(out.T_w_c, frame.t_s);
      out.state = TrackingState::kRecovered;
    } else {
      out.state = TrackingState::kLost;
    }
    out.render_ms = ms_since(t0);
    return out;
  }
  render_model(map, frame.camera, prediction);
  out.render_ms = ms_since(t0);
  const auto t1 = Clock::now();
  const CoarseResult coarse = coarse_.track(frame, model_, prediction);
  out.coarse_ms = ms_since(t1);
  set_coarse_quality(coarse, coarse.iterations, out.quality);
  if (!quality_ok(coarse, prediction)) {
    lost_ = true;
    recovery_cursor_ = 0;
    out.state = TrackingState::kLost;
    return out;
  }
  out.T_w_c = coarse.T_w_c;
  if (config_.fine_enabled) {
    const double left_ms = config_.budget_ms > 0.0 ? config_.budget_ms - ms_since(t0) : 0.0;
    if (config_.budget_ms <= 0.0 || left_ms > 0.0) {
      const auto t2 = Clock::now();
      const FineResult fine = fine_.refine(raster_, map, frame, out.T_w_c, left_ms);
      out.fine_ms = ms_since(t2);
      out.T_w_c = fine.T_w_c;
      out.quality.fine_iterations = fine.iterations;
      out.quality.fine_loss_initial = fine.loss_initial;
      out.quality.fine_loss_final = fine.loss_final;
    }
  }
  accept(out.T_w_c, frame.t_s);
  out.state = TrackingState::kTracking;
  return out;
}

bool Tracker::relocalise(const ProcessedFrame& frame, const GaussianMap& map,
                         std::span<const SE3> keyframe_poses, int* cursor, TrackingResult& out) {
  const auto t0 = Clock::now();
  const int n = static_cast<int>(keyframe_poses.size());
  if (n == 0) return false;
  // Nearest keyframes to the last good pose first.
  recovery_order_.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) recovery_order_[static_cast<size_t>(i)] = i;
  std::stable_sort(recovery_order_.begin(), recovery_order_.end(), [&](int a, int b) {
    return pose_distance(T_w_prev_, keyframe_poses[a]) <
           pose_distance(T_w_prev_, keyframe_poses[b]);
  });
  CoarseTrackerConfig wide = config_.coarse;
  wide.max_point_distance_m = config_.recovery_max_point_distance_m;
  wide.pyramid_levels = config_.recovery_pyramid_levels;
  for (int tried = 0; tried < n; ++tried) {
    if (tried >= config_.recovery_keyframes && ms_since(t0) >= config_.recovery_budget_ms) break;
    const int k = recovery_order_[static_cast<size_t>((*cursor)++ % n)];
    const SE3& T_w_k = keyframe_poses[static_cast<size_t>(k)];
    render_model(map, frame.camera, T_w_k);
    const CoarseResult rough = coarse_.track(frame, model_, T_w_k, wide);
    if (!rough.valid) continue;
    render_model(map, frame.camera, rough.T_w_c);
    const CoarseResult r = coarse_.track(frame, model_, rough.T_w_c);
    if (!quality_ok(r, rough.T_w_c, true)) continue;
    out.T_w_c = r.T_w_c;
    set_coarse_quality(r, rough.iterations + r.iterations, out.quality);
    return true;
  }
  return false;
}

}  // namespace splatmap
