#pragma once
// Tracking: constant-velocity prediction -> render the map at the prediction -> coarse
// Gauss-Newton alignment (coarse_tracker.hpp) -> GS-SLAM fine render-and-compare refinement
// (fine_tracker.hpp) within the per-frame time budget -> quality check. A failed check marks
// the frame lost; while lost, each frame is re-tracked against the nearest keyframes' renders
// with a wider basin, and the first success is reported as recovered.

#include <cstdint>
#include <span>
#include <vector>

#include "core/common/status.hpp"
#include "core/frame/processed_frame.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/raster/rasterizer.hpp"
#include "core/tracking/coarse_tracker.hpp"
#include "core/tracking/fine_tracker.hpp"
#include "core/tracking/model_frame.hpp"

namespace splatmap {

enum class TrackingState : uint8_t {
  kInitializing,  ///< no map yet: this frame initialises it
  kTracking,      ///< tracked against the map
  kLost,          ///< the quality check failed; the pose is the prediction
  kRecovered,     ///< tracked again after being lost (re-localised against a keyframe)
};

/// Stable lower-case name: "initializing", "tracking", "lost", "recovered".
const char* tracking_state_name(TrackingState state);

struct TrackingQuality {
  double inlier_ratio = 0.0;  ///< coarse stage: associated / valid-depth pixels
  double rms_geo_m = 0.0;     ///< coarse stage: RMS point-to-plane residual, metres
  double rms_photo = 0.0;     ///< coarse stage: RMS intensity residual
  int coarse_iterations = 0;  ///< Gauss-Newton iterations
  int fine_iterations = 0;    ///< render-and-compare iterations
  double fine_loss_initial = 0.0;
  double fine_loss_final = 0.0;
};

struct TrackerConfig {
  CoarseTrackerConfig coarse;
  FineTrackerConfig fine;
  // Off by default: on this pipeline's maps it did not lower ATE and halved the frame rate
  // (measurements in README, Benchmarks).
  bool fine_enabled = false;  ///< run the fine (render-and-compare) stage
  double budget_ms = 70.0;    ///< per-frame tracking budget (render+coarse+fine), ms; <= 0 = none
  double model_min_alpha = 0.5;        ///< model pixels with less rendered opacity are holes
  double lost_min_inlier_ratio = 0.3;  ///< lost below this inlier ratio
  double lost_max_rms_geo_m = 0.03;    ///< lost above this point-to-plane RMS, metres
  double lost_max_jump_m = 0.3;        ///< lost if the pose moves further from the prediction, m
  double lost_max_jump_deg = 30.0;     ///< ... or turns further from it, degrees
  int recovery_keyframes = 3;          ///< nearest keyframes tried per lost frame (>= 1)
  double recovery_max_point_distance_m = 0.25;  ///< association distance while recovering, m
  int recovery_pyramid_levels = 4;              ///< pyramid levels while recovering

  /// Checks the fields; the error names the field (prefix "tracking.") and its bound.
  Status validate() const;
};

struct TrackingResult {
  SE3 T_w_c;
  TrackingState state = TrackingState::kInitializing;
  TrackingQuality quality;
  double render_ms = 0.0;  ///< model render at the prediction
  double coarse_ms = 0.0;
  double fine_ms = 0.0;
};

class Tracker {
 public:
  /// `raster` configures the tracking thread's rasterizer. Configs must validate (checked).
  Tracker(const TrackerConfig& config, const raster::RasterConfig& raster);
  ~Tracker();

  /// Starts (or restarts) at pose T_w_c at time t_s with zero velocity.
  void reset(const SE3& T_w_c, double t_s);

  /// Tracks `frame` against `map`. `keyframe_poses` (T_w_c) are the recovery candidates.
  TrackingResult track(const ProcessedFrame& frame, const GaussianMap& map,
                       std::span<const SE3> keyframe_poses);

  bool lost() const { return lost_; }

 private:
  SE3 predict(double t_s) const;
  bool quality_ok(const CoarseResult& r, const SE3& prediction) const;
  void render_model(const GaussianMap& map, const PinholeCamera& camera, const SE3& T_w_m);
  bool recover(const ProcessedFrame& frame, const GaussianMap& map,
               std::span<const SE3> keyframe_poses, TrackingResult& out);
  void accept(const SE3& T_w_c, double t_s);

  TrackerConfig config_;
  raster::Rasterizer raster_;
  CoarseTracker coarse_;
  FineTracker fine_;
  ModelFrame model_;
  std::vector<int32_t> model_ids_;  // Gaussians rendered for the model (reused buffer)
  SE3 T_w_prev_;                    // last accepted pose
  SE3 T_prev_prev_;                 // the one before (velocity)
  double t_prev_s_ = 0.0;
  double dt_prev_s_ = 0.0;  // time between the last two accepted poses, 0 = no velocity
  bool lost_ = false;
};

}  // namespace splatmap
