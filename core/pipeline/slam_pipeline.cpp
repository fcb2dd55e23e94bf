#include "core/pipeline/slam_pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "core/common/timing.hpp"
#include "core/masking/dynamic_masks.hpp"

namespace splatmap {
namespace {

using Clock = SteadyClock;

Executor& or_serial(Executor* executor) { return executor ? *executor : serial(); }

}  // namespace

Status PipelineConfig::validate() const {
  if (auto e = processing.validate()) return e;
  if (auto e = tracking.validate()) return e;
  if (auto e = keyframes.validate()) return e;
  if (auto e = mapping.validate()) return e;
  if (auto e = map_budget.validate()) return e;
  if (auto e = compaction.validate()) return e;
  if (auto e = masking.validate()) return e;
  if (auto e = raster.validate()) return e;
  auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, m}; };
  if (tracking_threads < 1) {
    return bad("tracking_threads must be >= 1, got " + std::to_string(tracking_threads));
  }
  if (mapping_threads < 1) {
    return bad("mapping_threads must be >= 1, got " + std::to_string(mapping_threads));
  }
  return std::nullopt;
}

SlamPipeline::SlamPipeline(const PipelineConfig& config, PipelineExecutors executors,
                           std::unique_ptr<SemanticPrior> prior)
    : config_(config),
      prior_(std::move(prior)),
      tracker_(config.tracking, config.raster, or_serial(executors.tracking)),
      selector_(config.keyframes),
      mapper_(config.mapping, config.raster, config.map_budget, config.compaction, config.masking,
              config.tracking.model_min_alpha, or_serial(executors.mapping)) {
  SPLATMAP_CHECK(!config.validate(), "SlamPipeline: invalid config");
  if (!prior_) {
    Result<std::unique_ptr<SemanticPrior>> made = make_semantic_prior(config.masking);
    SPLATMAP_CHECK(made.ok(), "SlamPipeline: the semantic prior cannot be made");
    prior_ = std::move(made.value());
  }
  mapper_.set_interrupt_flag(&keyframe_waiting_);
}

SlamPipeline::~SlamPipeline() = default;

FrameResult SlamPipeline::track(const RgbdFrame& frame) {
  const auto t0 = Clock::now();
  FrameResult out;
  out.index = frame.index;
  out.t_s = frame.t_s;
  prepare_frame(frame, config_.processing, frame_);  // masks enter here as frame_.weight
  apply_semantic_prior(frame, out);
  visibility_valid_ = false;
  out.timings.prepare_ms = ms_since(t0);
  int map_segment = 0;
  const std::shared_ptr<const GaussianMap> map = tracking_map(&map_segment);
  if (!map) {  // initialisation: the first frame becomes keyframe 0 at the identity pose
    out.state = TrackingState::kInitializing;
    if (!initialised_) {
      initialised_ = true;
      tracker_.reset(SE3::identity(), frame.t_s);
      oracle_origin_ = frame.T_w_c_gt;
      begin_segment(0, SE3::identity(), nullptr);
      out.is_keyframe = true;
      out.keyframe_id = pending_->id;
    }
    out.timings.track_ms = ms_since(t0);
    return out;
  }
  out.segment = segment_;
  if (map_segment != segment_) {  // the segment's first keyframe is not mapped yet
    out.T_w_c = tracker_.last_good_pose();
    out.state = TrackingState::kLost;
    out.timings.track_ms = ms_since(t0);
    return out;
  }
  const TrackingResult tracked = tracker_.track(frame_, *map, keyframe_poses_);
  out.T_w_c = tracked.T_w_c;
  out.T_w_predicted = tracked.T_w_predicted;
  out.state = tracked.state;
  out.quality = tracked.quality;
  out.timings.render_ms = tracked.render_ms;
  out.timings.coarse_ms = tracked.coarse_ms;
  out.timings.fine_ms = tracked.fine_ms;
  visibility_valid_ = tracked.state == TrackingState::kTracking;  // rendered at the prediction
  out.map_size = static_cast<int64_t>(map->size());
  {
    const std::lock_guard<std::mutex> lock(map_mutex_);
    out.map_version = map_version_;
  }
  SE3 T_w_map = out.T_w_c;  // where keyframes are posed: tracking's, or the truth (oracle)
  if (oracle_poses_ && oracle_origin_ && frame.T_w_c_gt && tracked.state != TrackingState::kLost) {
    T_w_map = oracle_origin_->inverse() * *frame.T_w_c_gt;
    tracker_.correct_last_pose(T_w_map);
  }
  if (tracked.state == TrackingState::kLost) {
    handle_lost(map, out);
  } else if (tracked.state == TrackingState::kRecovered) {
    kept_cursor_ = 0;
  }
  // While lost the map is not updated: no keyframes.
  const bool mapping_idle = keyframes_mapped_.load() == next_keyframe_id_;
  const bool urgent = out.quality.overlap < config_.keyframes.urgent_overlap &&
                      keyframes_started_.load() == next_keyframe_id_;
  if (!out.is_keyframe && out.state != TrackingState::kLost && (mapping_idle || urgent) &&
      selector_.select(T_w_map, out.quality)) {
    if (!mapping_idle) keyframe_waiting_.store(true);
    keyframe_poses_.push_back(T_w_map);
    pending_ = make_keyframe(T_w_map);
    out.is_keyframe = true;
  }
  if (out.is_keyframe) out.keyframe_id = pending_->id;  // this frame's (also from handle_lost)
  out.timings.track_ms = ms_since(t0);
  return out;
}

void SlamPipeline::handle_lost(const std::shared_ptr<const GaussianMap>& map, FrameResult& out) {
  if (kept_) {
    TrackingResult r;
    if (tracker_.relocalise(frame_, *kept_->map, kept_->keyframe_poses, &kept_cursor_, r)) {
      // Back to the kept map; the interim segment is dropped.
      KeptSegment kept = std::move(*kept_);
      kept_.reset();
      kept_cursor_ = 0;
      keyframe_poses_ = std::move(kept.keyframe_poses);
      tracker_.reset(r.T_w_c, frame_.t_s);
      begin_segment(kept.segment, r.T_w_c, std::move(kept.map));
      out.T_w_c = r.T_w_c;
      out.quality = r.quality;
      out.state = TrackingState::kRecovered;
      out.segment = segment_;
      out.is_keyframe = true;
      return;
    }
  }
  if (frame_.t_s - tracker_.last_good_t_s() <= config_.tracking.reinit_after_s) return;
  // Keep the map with more keyframes for a later relocalisation.
  if (!kept_ || keyframe_poses_.size() >= kept_->keyframe_poses.size()) {
    kept_ = KeptSegment{map, std::move(keyframe_poses_), segment_};
    kept_cursor_ = 0;
  }
  keyframe_poses_.clear();
  const SE3 start = tracker_.last_good_pose();
  tracker_.reset(start, frame_.t_s);
  ++segments_started_;
  begin_segment(segments_started_, start, nullptr);
  out.T_w_c = start;
  out.state = TrackingState::kNewSegment;
  out.segment = segment_;
  out.is_keyframe = true;
}

void SlamPipeline::begin_segment(int segment, const SE3& T_w_c,
                                 std::shared_ptr<const GaussianMap> start_map) {
  segment_ = segment;
  selector_.force(T_w_c);
  keyframe_poses_.push_back(T_w_c);
  if (keyframes_mapped_.load() != next_keyframe_id_) keyframe_waiting_.store(true);
  Keyframe kf = make_keyframe(T_w_c);
  kf.starts_segment = true;
  kf.start_map = std::move(start_map);
  pending_ = std::move(kf);
}

Keyframe SlamPipeline::make_keyframe(const SE3& T_w_c) {
  Keyframe kf;
  kf.id = next_keyframe_id_++;
  kf.frame = frame_.clone();
  kf.T_w_c = T_w_c;
  if (visibility_valid_) kf.visibility = tracker_.model().alpha.clone();
  kf.segment = segment_;
  return kf;
}

void SlamPipeline::apply_semantic_prior(const RgbdFrame& frame, FrameResult& out) {
  const MaskingConfig& m = config_.masking;
  const bool own_masks = !frame.mask.empty();  // frame_.weight holds them now
  const bool prior_is_own = m.semantic_source() == SemanticSource::kRecording;
  if (own_masks && !(m.enabled && prior_is_own)) {
    frame_.weight.copyTo(frame_.reference_mask);  // ground truth for the IoU
  } else {
    frame_.reference_mask.release();
  }
  if (!m.enabled || !(prior_is_own || prior_)) {
    frame_.weight.setTo(1.0f);
  } else if (prior_) {
    out.prior_failed = prior_->compute(frame_, frame_.weight).has_value();
  }
  if (m.enabled) dilate_dynamic(frame_.weight, m.dilation_px, frame_.weight);
  out.masked_fraction = 1.0 - cv::mean(frame_.weight)[0];
  // A failed prior is counted (prior_failed), not scored: its all-static mask says nothing of it.
  out.prior_iou = frame_.reference_mask.empty() || out.prior_failed
                      ? std::numeric_limits<double>::quiet_NaN()
                      : dynamic_iou(frame_.weight, frame_.reference_mask);
  // No data (the undistortion border): nothing to track or map there, whatever the prior says.
  if (!frame_.no_data.empty()) frame_.weight.setTo(0.0f, frame_.no_data);
}

std::shared_ptr<const GaussianMap> SlamPipeline::tracking_map(int* segment) const {
  const std::lock_guard<std::mutex> lock(map_mutex_);
  *segment = published_segment_;
  return published_;
}

std::optional<Keyframe> SlamPipeline::take_keyframe() {
  std::optional<Keyframe> out = std::move(pending_);
  pending_.reset();
  return out;
}

MappingResult SlamPipeline::map(Keyframe keyframe) {
  const int64_t id = keyframe.id;
  keyframes_started_.store(id + 1);
  keyframe_waiting_.store(false);
  if (keyframe.starts_segment) {
    mapper_.restore(keyframe.start_map ? GaussianMap(*keyframe.start_map)
                                       : GaussianMap(mapper_.map().sh_degree()));
    mapper_segment_ = keyframe.segment;
  }
  // Tracking gets the new geometry as soon as it exists, then the optimised map.
  MappingResult result = mapper_.add_keyframe(std::move(keyframe), [this] { publish_map(); });
  publish_map();
  keyframes_mapped_.store(id + 1);  // the id, not a count: a dropped keyframe cannot stall this
  return result;
}

int SlamPipeline::refine(int iterations, double budget_ms) {
  const int done = mapper_.refine(iterations, budget_ms);
  if (done > 0) publish_map();
  return done;
}

int SlamPipeline::final_refine(const std::atomic<bool>& stop, int iterations,
                               const std::function<void()>& on_step) {
  const MapperConfig& c = config_.mapping;
  const int total =
      iterations >= 0
          ? iterations
          : static_cast<int>(std::lround(c.final_refine_per_keyframe *
                                         static_cast<double>(mapper_.kept_keyframes())));
  constexpr int kStep = 5;  // iterations between publications and stop checks
  const SteadyClock::time_point t0 = SteadyClock::now();
  int done = 0;
  while (done < total && !stop.load()) {
    double left_ms = 0.0;  // no limit
    if (c.final_refine_budget_ms > 0.0) {
      left_ms = c.final_refine_budget_ms - ms_since(t0);
      if (left_ms <= 0.0) break;
    }
    const int n = mapper_.refine_kept(std::min(kStep, total - done), left_ms);
    if (n == 0) break;  // empty window, or the budget left no room for another iteration
    publish_map();
    if (on_step) on_step();
    done += n;
  }
  return done;
}

void SlamPipeline::compact(const std::vector<uint8_t>& keep) {
  mapper_.compact(keep);
  publish_map();
}

void SlamPipeline::resume(GaussianMap map, const SE3& T_w_c, double t_s) {
  SPLATMAP_CHECK(!initialised_, "SlamPipeline::resume: frames were already tracked");
  SPLATMAP_CHECK(!map.empty() && !map.validate(), "SlamPipeline::resume: empty or invalid map");
  initialised_ = true;
  tracker_.reset(T_w_c, t_s);
  selector_.force(T_w_c);
  keyframe_poses_.push_back(T_w_c);
  mapper_.restore(std::move(map));
  publish_map();
}

FrameResult SlamPipeline::process(const RgbdFrame& frame) {
  FrameResult result = track(frame);
  if (std::optional<Keyframe> kf = take_keyframe()) {
    const auto t0 = Clock::now();
    map(std::move(*kf));
    result.timings.map_ms = ms_since(t0);
  }
  return result;
}

std::shared_ptr<const GaussianMap> SlamPipeline::map_snapshot(int64_t* version) const {
  const std::lock_guard<std::mutex> lock(map_mutex_);
  if (version != nullptr) *version = map_version_;
  return published_;
}

void SlamPipeline::publish_map() {
  // A map let go of by every holder comes back through the recycler's mutex, so its readers'
  // last accesses happen before it is overwritten here (checking use_count() == 1 instead, as
  // before, is a data race: ThreadSanitizer, deploy/sanitize.sh thread).
  std::unique_ptr<GaussianMap> next;
  {
    const std::lock_guard<std::mutex> lock(recycler_->mutex);
    next = std::move(recycler_->spare);
  }
  if (!next) next = std::make_unique<GaussianMap>(mapper_.map().sh_degree());
  *next = mapper_.map();  // vectors keep their capacity
  std::shared_ptr<const GaussianMap> shared(
      next.release(), [recycler = recycler_](const GaussianMap* map) {
        std::unique_ptr<GaussianMap> back(const_cast<GaussianMap*>(map));
        const std::lock_guard<std::mutex> lock(recycler->mutex);
        recycler->spare.swap(back);  // an older spare is freed as `back` goes
      });
  const std::lock_guard<std::mutex> lock(map_mutex_);
  published_ = std::move(shared);
  published_segment_ = mapper_segment_;
  ++map_version_;
}

}  // namespace splatmap
