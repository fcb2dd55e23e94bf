#pragma once
// Tracking: constant-velocity prediction -> render the map at the prediction -> coarse
// Gauss-Newton alignment (coarse_tracker.hpp) -> GS-SLAM fine render-and-compare refinement
// (fine_tracker.hpp) within the per-frame time budget -> quality check. A failed check marks
// the frame lost; while lost, each frame is re-tracked against keyframes' renders with a wider
// basin (nearest to the last good pose first; each lost frame goes on where the previous one
// stopped, for at least recovery_keyframes keyframes and while recovery_budget_ms lasts, so
// every keyframe is tried within a bounded time per frame), and the first success is reported
// as recovered. Starting a new map segment when that keeps failing is the pipeline's part.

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
  kNewSegment,    ///< lost too long: a new map segment starts here at the last good pose
};

/// Stable lower-case name: "initializing", "tracking", "lost", "recovered", "new_segment".
const char* tracking_state_name(TrackingState state);

struct TrackingQuality {
  double inlier_ratio = 0.0;  ///< coarse stage: associated / covered pixels (coarse_tracker.hpp)
  double rms_geo_m = 0.0;     ///< coarse stage: RMS point-to-plane residual, metres
  double rms_photo = 0.0;     ///< coarse stage: RMS intensity residual
  int coarse_iterations = 0;  ///< Gauss-Newton iterations
  int fine_iterations = 0;    ///< render-and-compare iterations
  double fine_loss_initial = 0.0;
  double fine_loss_final = 0.0;
  double coverage = 0.0;  ///< coarse stage: covered / valid-depth pixels (map coverage)
  double overlap = 0.0;   ///< coarse stage: associated / valid-depth pixels
};

struct TrackerConfig {
  CoarseTrackerConfig coarse;
  FineTrackerConfig fine;
  // Off by default: on this pipeline's maps it did not lower ATE and halved the frame rate
  // (measurements in README, Benchmarks).
  bool fine_enabled = false;  ///< run the fine (render-and-compare) stage
  double budget_ms = 70.0;    ///< per-frame tracking budget (render+coarse+fine), ms; <= 0 = none
  double model_min_alpha = 0.5;  ///< model pixels with less rendered opacity are holes
  /// The tracking model is rendered with raster blend surface while most Gaussians in it took fewer
  /// mapping optimiser steps than this (a map of seeds), else composited as the map was fit.
  int surface_model_max_steps = 30;    ///< model: surface blend while most Gaussians took fewer
                                       ///< mapping steps than this, else compositing (0 = always)
  double lost_min_inlier_ratio = 0.7;  ///< lost below this inlier ratio (over covered pixels)
  double lost_min_coverage = 0.3;      ///< lost when the map covers less of the frame than this
  double lost_max_rms_geo_m = 0.03;    ///< lost above this point-to-plane RMS, metres
  double lost_max_jump_m = 0.3;        ///< lost if the pose moves further from the prediction, m
  double lost_max_jump_deg = 30.0;     ///< ... or turns further from it, degrees
  int recovery_keyframes = 2;          ///< keyframes tried per lost frame at least (>= 1)
  double recovery_budget_ms = 60.0;    ///< more keyframes are tried while this lasts, ms
  /// Relocalisation has no prediction to check a jump against, and point-to-plane residuals
  /// alone can slide along a wall: it must explain more of the frame than tracking must.
  double recovery_min_inlier_ratio = 0.85;  ///< a relocalised pose needs this inlier ratio
  double recovery_min_coverage = 0.6;       ///< ... and this coverage
  // Frame time; SlamPipeline starts the segment and keeps the old map for relocalisation.
  double reinit_after_s = 1.0;  ///< lost longer than this: new map segment at the last good pose, s
  double recovery_max_point_distance_m = 0.25;  ///< association distance while recovering, m
  int recovery_pyramid_levels = 4;              ///< pyramid levels while recovering

  /// Checks the fields; the error names the field (prefix "tracking.") and its bound.
  Status validate() const;
};

struct TrackingResult {
  SE3 T_w_c;
  SE3 T_w_predicted;  ///< the motion model's prediction the frame was tracked from
  TrackingState state = TrackingState::kInitializing;
  TrackingQuality quality;
  double render_ms = 0.0;  ///< model render at the prediction
  double coarse_ms = 0.0;
  double fine_ms = 0.0;
};

/// Blend of the tracking model render of `map` (Gaussians `ids`, empty = all): kSurface while
/// at least half of them took fewer than `max_steps` mapping optimiser steps
/// (GaussianStats::optimised_steps), else kComposite; max_steps <= 0: always kComposite.
raster::Blend tracking_model_blend(const GaussianMap& map, std::span<const int32_t> ids,
                                   int max_steps);

class Tracker {
 public:
  /// `raster` configures the tracking thread's rasterizer, which runs on `executor` (must
  /// outlive this). Configs must validate (checked).
  Tracker(const TrackerConfig& config, const raster::RasterConfig& raster,
          Executor& executor = serial());
  ~Tracker();

  /// Starts (or restarts) at pose T_w_c at time t_s with zero velocity.
  void reset(const SE3& T_w_c, double t_s);

  /// Replaces the last accepted pose (kept velocity: from the one before to T_w_c). For
  /// SlamPipeline::set_oracle_poses, which corrects each tracked pose to the ground truth.
  void correct_last_pose(const SE3& T_w_c) { T_w_prev_ = T_w_c; }

  /// Tracks `frame` against `map`. `keyframe_poses` (T_w_c) are the recovery candidates.
  TrackingResult track(const ProcessedFrame& frame, const GaussianMap& map,
                       std::span<const SE3> keyframe_poses);

  bool lost() const { return lost_; }
  /// The map as rendered for the last track() or relocalise() call (its opacity is the
  /// visibility the masks use, dynamic_masks.hpp).
  const ModelFrame& model() const { return model_; }
  /// Time of the last accepted pose, seconds.
  double last_good_t_s() const { return t_prev_s_; }
  /// The last accepted pose.
  const SE3& last_good_pose() const { return T_w_prev_; }

  /// Relocalises `frame` against `map` at its keyframes (see the header comment), going on from
  /// *cursor (keyframes already tried in this episode; updated). On success fills out's pose and
  /// quality and returns true; the tracker's own state is left as is (reset() adopts a pose).
  bool relocalise(const ProcessedFrame& frame, const GaussianMap& map,
                  std::span<const SE3> keyframe_poses, int* cursor, TrackingResult& out);

 private:
  SE3 predict(double t_s) const;
  bool quality_ok(const CoarseResult& r, const SE3& prediction, bool relocalising = false) const;
  void render_model(const GaussianMap& map, const PinholeCamera& camera, const SE3& T_w_m);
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
  int recovery_cursor_ = 0;          // keyframes tried against the current map in this lost episode
  std::vector<int> recovery_order_;  // scratch of relocalise()
};

}  // namespace splatmap
