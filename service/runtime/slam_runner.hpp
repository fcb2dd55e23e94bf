#pragma once
// The service's threads around the SLAM pipeline:
//   capture thread:  source.next() -> bounded frame queue (waits when offline; drops the oldest
//                    frame when the source is live/real-time, so tracking always gets the latest)
//   calling thread:  tracking (SlamPipeline::track) -> keyframes to the mapping queue
//   mapping thread:  SlamPipeline::map() per keyframe; publishes maps for tracking; while no
//                    keyframe waits (mapping.idle_refine), SlamPipeline::refine() one iteration
//                    at a time, so the thread's idle time goes into the map
// Frames are recycled through a free list, so steady state does not allocate per frame.
// With async_mapping off, tracking and mapping run in turn on the calling thread (deterministic).

#include <atomic>
#include <cstdint>
#include <functional>

#include "core/pipeline/slam_pipeline.hpp"
#include "drivers/frame_source.hpp"

namespace splatmap {

struct RunnerConfig {
  bool async_mapping = true;  ///< mapping on its own thread (false: in turn, deterministic)
  bool drop_frames = false;   ///< live source: drop the oldest queued frame instead of waiting
  int frame_queue = 2;        ///< capture -> tracking queue capacity (>= 1)
  int keyframe_queue = 2;     ///< tracking -> mapping queue capacity (>= 1); oldest dropped
  int64_t max_frames = -1;    ///< stop after this many frames read (-1 = all)
};

struct RunnerStats {
  int64_t frames_read = 0;        ///< valid frames from the source
  int64_t frames_skipped = 0;     ///< bad frames the source skipped (corrupt, missing depth, ...)
  int64_t frames_dropped = 0;     ///< frames dropped because tracking fell behind
  int64_t frames_tracked = 0;     ///< frames through track()
  int64_t keyframes = 0;          ///< keyframes selected
  int64_t keyframes_dropped = 0;  ///< keyframes dropped because mapping fell behind
  int64_t keyframes_mapped = 0;
  int64_t idle_iterations = 0;  ///< optimisation iterations run while no keyframe waited
  int64_t lost_frames = 0;
  int64_t recoveries = 0;
  int64_t new_segments = 0;  ///< map segments started after being lost too long
  double wall_s = 0.0;       ///< from start to the last keyframe mapped
  bool stopped = false;      ///< ended by the stop flag rather than by the source
};

/// Counts readable while run() is going (for the daemon's status), summed over run() calls.
struct RunnerCounters {
  std::atomic<int64_t> frames_read{0};
  std::atomic<int64_t> frames_skipped{0};
  std::atomic<int64_t> frames_dropped{0};
  std::atomic<int64_t> keyframes_dropped{0};
};

class SlamRunner {
 public:
  /// Called on the tracking thread for every tracked frame (the frame as processed).
  using ResultCallback = std::function<void(const FrameResult&, const ProcessedFrame&)>;
  /// Called on the mapping thread after each keyframe is mapped.
  using MappingCallback = std::function<void(const MappingResult&)>;
  /// Called on the capture thread for each frame the source skipped.
  using SkipCallback = std::function<void(int64_t frame_number, const Error&)>;

  SlamRunner(SlamPipeline& pipeline, FrameSource& source, const RunnerConfig& config)
      : pipeline_(pipeline), source_(source), config_(config) {}

  /// Live counts; safe to read from any thread during run().
  const RunnerCounters& counters() const { return counters_; }

  /// Runs until the source ends, max_frames, or `stop` becomes true; then maps the keyframes
  /// still queued and returns. Callbacks may be empty.
  RunnerStats run(const std::atomic<bool>& stop, const ResultCallback& on_result,
                  const MappingCallback& on_mapped = {}, const SkipCallback& on_skip = {});

 private:
  SlamPipeline& pipeline_;
  FrameSource& source_;
  RunnerConfig config_;
  RunnerCounters counters_;
};

}  // namespace splatmap
