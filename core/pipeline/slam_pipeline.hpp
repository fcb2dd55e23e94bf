#pragma once
// The SLAM pipeline: a thin orchestrator over the stages, in the order of the paper.
//   tracking side, one call per frame:  prepare (resolution, semantic prior M'_sem, dilation)
//                                       -> track -> keyframe?
//   mapping side, one call per keyframe: expand -> optimise -> prune -> publish the map
// The two sides may run on two threads owned by the caller (the service): track() and map()
// are safe to call concurrently; each side must be driven by one thread. Tracking always renders
// the latest published map, so mapping never blocks it. process() runs both in turn
// (deterministic: used by tests and by offline runs that ask for it).
//
// Never lost forever: a lost frame is relocalised against the keyframes of the current map
// (tracker.hpp) and, when that fails, of the map segment kept from before (below). When tracking
// stays lost for tracking.reinit_after_s, a new map segment starts: the current map is kept
// (at most one kept segment: the one with more keyframes), the frame becomes the first keyframe
// of a fresh map at the last good pose (state new_segment) and tracking goes on in it. A later
// lost frame that relocalises against the kept map switches back to it (state recovered), so the
// trajectory returns to the kept map's frame; the interim segment is dropped. Segment changes
// travel to the mapping side with their keyframe (Keyframe::starts_segment), so they are
// ordered with the mapping work; until that keyframe is mapped, frames are reported lost at the
// segment's start pose.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "core/common/executor.hpp"
#include "core/common/status.hpp"
#include "core/frame/processed_frame.hpp"
#include "core/frame/rgbd_frame.hpp"
#include "core/mapping/keyframe.hpp"
#include "core/mapping/mapper.hpp"
#include "core/masking/masking_config.hpp"
#include "core/masking/semantic_prior.hpp"
#include "core/pipeline/keyframe_selector.hpp"
#include "core/tracking/tracker.hpp"

namespace splatmap {

struct PipelineConfig {
  ProcessingConfig processing;
  TrackerConfig tracking;
  KeyframeConfig keyframes;
  MapperConfig mapping;
  MapBudgetConfig map_budget;
  CompactionConfig compaction;
  MaskingConfig masking;
  raster::RasterConfig raster;  ///< rasterizer settings
  int tracking_threads = 1;     ///< threads the service gives the tracking side (>= 1)
  int mapping_threads = 1;      ///< threads the service gives the mapping side (>= 1)

  /// Checks every stage's config; the error names the field and its bound.
  Status validate() const;
};

struct StageTimings {
  double prepare_ms = 0.0;  ///< resolution change, conversion, masks
  double render_ms = 0.0;   ///< model render at the prediction
  double coarse_ms = 0.0;   ///< Gauss-Newton stage
  double fine_ms = 0.0;     ///< render-and-compare stage
  double track_ms = 0.0;    ///< whole track() call
  double map_ms = 0.0;      ///< mapping of this frame's keyframe when run by process()
};

/// What every frame returns.
struct FrameResult {
  int64_t index = 0;
  double t_s = 0.0;
  SE3 T_w_c;
  SE3 T_w_predicted;  ///< the motion model's prediction (tracker.hpp)
  TrackingState state = TrackingState::kInitializing;
  TrackingQuality quality;
  bool is_keyframe = false;
  int64_t keyframe_id = -1;      ///< the keyframe's id when is_keyframe (keyframe_pose())
  int64_t map_size = 0;          ///< Gaussians in the map tracking used
  int64_t map_version = 0;       ///< publication count of that map (0 = none yet)
  int segment = 0;               ///< map segment of the pose (a new one after reinit_after_s lost)
  double masked_fraction = 0.0;  ///< pixels the semantic prior M'_sem masks (after dilation)
  double prior_iou = 0.0;        ///< dynamic IoU of M'_sem vs the frame's own mask (NaN: none, or
                                 ///< the prior failed on this frame)
  bool prior_failed = false;     ///< the semantic prior failed on this frame (all static used)
  StageTimings timings;
};

/// Where each side's loops run (core/common/executor.hpp). The pipeline starts no threads: the
/// service makes them (service/runtime/thread_pool.hpp, PipelinePools, sized by
/// tracking_threads and mapping_threads). Null: that side runs on its calling thread. The
/// executors must outlive the pipeline.
struct PipelineExecutors {
  Executor* tracking = nullptr;
  Executor* mapping = nullptr;
};

class SlamPipeline {
 public:
  /// config must validate (checked). `prior` computes M_sem for masking.semantic onnx / hog;
  /// null = made from the config (make_semantic_prior, which must then succeed: checked).
  SlamPipeline(const PipelineConfig& config, PipelineExecutors executors,
               std::unique_ptr<SemanticPrior> prior = nullptr);
  ~SlamPipeline();

  /// Tracking side. Until the first keyframe has been mapped, frames initialise (the first one
  /// is the keyframe at the identity pose; later ones wait and are reported as initializing).
  /// While the previous keyframe is still being mapped, a new one is selected only when the map
  /// covers too little of the frame (inlier ratio below keyframes.urgent_overlap); it then cuts
  /// the running optimisation short, so new geometry reaches tracking first. At most one
  /// keyframe ever waits, so a mapping thread that falls behind spaces keyframes out instead of
  /// queueing stale ones.
  FrameResult track(const RgbdFrame& frame);
  /// The keyframe chosen by the last track(), moved out; empty if it chose none.
  std::optional<Keyframe> take_keyframe();

  /// Mapping side: maps a keyframe and publishes the new map for tracking.
  MappingResult map(Keyframe keyframe);
  /// Mapping side: extra optimisation over the keyframe window, then publishes. Returns the
  /// iterations run.
  int refine(int iterations, double budget_ms);
  /// Mapping side, once a finite source has ended and every keyframe is mapped:
  /// Mapper::refine_kept() for mapping.final_refine_per_keyframe iterations per keyframe the
  /// mapper holds (window and history), within
  /// mapping.final_refine_budget_ms; `iterations` >= 0 replaces that count. Runs in steps of a
  /// few iterations, each published (then `on_step`, if set, is called), and ends after the
  /// step in which `stop` is set. Returns the iterations run.
  int final_refine(const std::atomic<bool>& stop, int iterations = -1,
                   const std::function<void()>& on_step = {});
  /// Mapping side (or when it is idle): keyframes refinement can view (window + history).
  size_t kept_keyframes() const { return mapper_.kept_keyframes(); }
  /// Mapping side compaction hook: keeps Gaussians with keep[i] != 0 (optimiser remapped).
  void compact(const std::vector<uint8_t>& keep);

  /// Continues from a saved map and camera pose (the daemon's --resume). Call before the first
  /// track(): frames are then tracked against `map` from T_w_c instead of initialising a new
  /// map; the keyframe window starts empty. `map` must validate (checked) and be non-empty.
  void resume(GaussianMap map, const SE3& T_w_c, double t_s);

  /// track() then, for a keyframe, map(); timings.map_ms says how long mapping took.
  FrameResult process(const RgbdFrame& frame);

  /// Diagnostic (call before the first track()): maps at ground-truth poses. Each frame is still
  /// tracked from the prediction and reported with its tracked pose, but the tracker's history,
  /// keyframe selection and keyframes then take the frame's ground truth (relative to the first
  /// frame's), so the map is posed correctly and each reported pose carries only that frame's
  /// tracking error: ATE then measures the tracker against a correct map, without drift.
  /// Frames without ground truth (or lost ones) are handled as usual.
  void set_oracle_poses(bool on) { oracle_poses_ = on; }

  /// The latest published map (thread-safe); null before the first keyframe is mapped.
  /// `version`, if given, receives its publication count (0 = none yet).
  std::shared_ptr<const GaussianMap> map_snapshot(int64_t* version = nullptr) const;
  /// Mapping side (or when it is idle): keyframe `id`'s pose as mapping left it (refined when
  /// mapping.lr_pose_* > 0); none where tracking's stands (Mapper::keyframe_pose).
  std::optional<SE3> keyframe_pose(int64_t id) const { return mapper_.keyframe_pose(id); }
  /// Map segments started so far after the first (tracking side).
  int segments_started() const { return segments_started_; }
  /// The last frame track() prepared (tracking side).
  const ProcessedFrame& last_frame() const { return frame_; }
  const PipelineConfig& config() const { return config_; }

 private:
  void publish_map();
  /// Tracking side: M'_sem of frame_ from `frame`'s mask or the prior, dilated (header).
  void apply_semantic_prior(const RgbdFrame& frame, FrameResult& out);
  /// Tracking side: the published map and the segment it belongs to.
  std::shared_ptr<const GaussianMap> tracking_map(int* segment) const;
  /// Tracking side: a keyframe of `frame_` at T_w_c in the current segment, with the next id.
  Keyframe make_keyframe(const SE3& T_w_c);
  /// Tracking side: queues `frame_` as the first keyframe of `segment` at T_w_c.
  void begin_segment(int segment, const SE3& T_w_c, std::shared_ptr<const GaussianMap> start_map);
  /// Tracking side, after a lost frame: relocalise against the kept segment or start a new
  /// one (header comment). Updates `out`.
  void handle_lost(const std::shared_ptr<const GaussianMap>& map, FrameResult& out);

  /// A map segment kept for relocalisation.
  struct KeptSegment {
    std::shared_ptr<const GaussianMap> map;
    std::vector<SE3> keyframe_poses;
    int segment = 0;
  };

  PipelineConfig config_;
  // Tracking side.
  ProcessedFrame frame_;
  std::unique_ptr<SemanticPrior> prior_;
  bool visibility_valid_ = false;  // the tracker's model was rendered at frame_'s prediction
  Tracker tracker_;
  KeyframeSelector selector_;
  std::vector<SE3> keyframe_poses_;
  std::optional<Keyframe> pending_;
  int64_t next_keyframe_id_ = 0;
  bool initialised_ = false;
  bool oracle_poses_ = false;                  // set_oracle_poses
  std::optional<SE3> oracle_origin_;           // ground truth of the first frame (identity pose)
  std::atomic<int64_t> keyframes_started_{0};  // last keyframe id map() began + 1
  std::atomic<int64_t> keyframes_mapped_{0};   // last keyframe id map() finished + 1
  std::atomic<bool> keyframe_waiting_{false};  // interrupts the mapper's optimisation
  int segment_ = 0;                            // segment tracking is in
  int segments_started_ = 0;                   // segments started after the first
  std::optional<KeptSegment> kept_;            // the segment kept for relocalisation
  int kept_cursor_ = 0;                        // keyframes of kept_ tried in this lost episode
  // Mapping side.
  Mapper mapper_;
  // Shared: the published map.
  mutable std::mutex map_mutex_;
  std::shared_ptr<const GaussianMap> published_;
  /// Publications nobody holds any more come back here (the deleter of every published map
  /// puts it back, whichever thread drops the last reference), so publishing does not allocate.
  /// Shared with those deleters: it outlives the pipeline while a map is still held.
  struct MapRecycler {
    std::mutex mutex;
    std::unique_ptr<GaussianMap> spare;
  };
  std::shared_ptr<MapRecycler> recycler_ = std::make_shared<MapRecycler>();
  int64_t map_version_ = 0;
  int published_segment_ = 0;  // segment of published_
  int mapper_segment_ = 0;     // mapping side: segment the mapper's map belongs to
};

}  // namespace splatmap
