#include "service/runtime/slam_runner.hpp"

#include <chrono>
#include <memory>
#include <mutex>
#include <thread>

#include "service/runtime/bounded_queue.hpp"

namespace splatmap {
namespace {

using FramePtr = std::unique_ptr<RgbdFrame>;

/// Capture loop: reads frames into recycled buffers until the end, max_frames or stop.
void capture_loop(FrameSource& source, const RunnerConfig& config, const std::atomic<bool>& stop,
                  BoundedQueue<FramePtr>& frames, BoundedQueue<FramePtr>& free_frames,
                  const SlamRunner::SkipCallback& on_skip, RunnerStats& stats,
                  RunnerCounters& counters) {
  int64_t n = 0;
  while (!stop && (config.max_frames < 0 || stats.frames_read < config.max_frames)) {
    std::optional<FramePtr> slot = free_frames.try_pop();
    FramePtr frame = slot ? std::move(*slot) : std::make_unique<RgbdFrame>();
    const ReadResult r = source.next(*frame);
    ++n;
    if (r.status == ReadStatus::kEnd) break;
    if (r.status == ReadStatus::kSkipped) {
      ++stats.frames_skipped;
      counters.frames_skipped.fetch_add(1);
      if (on_skip) on_skip(n - 1, *r.error);
      free_frames.push_drop_oldest(std::move(frame));
      continue;
    }
    ++stats.frames_read;
    counters.frames_read.fetch_add(1);
    if (config.drop_frames) {
      if (std::optional<FramePtr> old = frames.push_drop_oldest(std::move(frame))) {
        ++stats.frames_dropped;
        counters.frames_dropped.fetch_add(1);
        free_frames.push_drop_oldest(std::move(*old));
      }
    } else if (!frames.push_wait(std::move(frame))) {
      break;
    }
  }
  frames.close();
}

}  // namespace

RunnerStats SlamRunner::run(const std::atomic<bool>& stop, const ResultCallback& on_result,
                            const MappingCallback& on_mapped, const SkipCallback& on_skip) {
  const auto t0 = std::chrono::steady_clock::now();
  RunnerStats stats;
  RunnerStats capture_stats;
  BoundedQueue<FramePtr> frames(static_cast<size_t>(config_.frame_queue));
  BoundedQueue<FramePtr> free_frames(static_cast<size_t>(config_.frame_queue) + 2);
  BoundedQueue<Keyframe> keyframes(static_cast<size_t>(config_.keyframe_queue));
  std::mutex stats_mutex;  // guards stats.keyframes_mapped from the mapping thread

  auto map_one = [&](Keyframe kf) {
    const MappingResult r = pipeline_.map(std::move(kf));
    {
      const std::lock_guard<std::mutex> lock(stats_mutex);
      ++stats.keyframes_mapped;
    }
    if (on_mapped) on_mapped(r);
  };
  std::thread capture([&] {
    capture_loop(source_, config_, stop, frames, free_frames, on_skip, capture_stats, counters_);
  });
  std::thread mapping;
  if (config_.async_mapping) {
    mapping = std::thread([&] {
      // Idle refinement waits for the first keyframe this thread pops: the initialising one is
      // mapped on the tracking thread, and only the queue orders this thread after it (TSan
      // found refine() reading the window while that keyframe was being mapped).
      const bool idle_refine = pipeline_.config().mapping.idle_refine;
      bool popped_one = false;
      for (;;) {
        const bool may_refine = idle_refine && popped_one;
        std::optional<Keyframe> kf = may_refine ? keyframes.try_pop() : keyframes.pop();
        if (!kf && may_refine && !keyframes.drained()) {
          const int done = pipeline_.refine(1, 0.0);
          if (done > 0) {
            const std::lock_guard<std::mutex> lock(stats_mutex);
            stats.idle_iterations += done;
            continue;
          }
          kf = keyframes.pop();  // nothing to refine yet (empty window): wait
        }
        if (!kf) break;  // closed and drained
        popped_one = true;
        map_one(std::move(*kf));
      }
    });
  }
  while (std::optional<FramePtr> frame = frames.pop()) {
    if (stop) break;
    const FrameResult result = pipeline_.track(**frame);
    ++stats.frames_tracked;
    if (result.state == TrackingState::kLost) ++stats.lost_frames;
    if (result.state == TrackingState::kRecovered) ++stats.recoveries;
    if (result.state == TrackingState::kNewSegment) ++stats.new_segments;
    if (std::optional<Keyframe> kf = pipeline_.take_keyframe()) {
      ++stats.keyframes;
      // The initialising keyframe is mapped before the next frame is tracked.
      if (!config_.async_mapping || result.state == TrackingState::kInitializing) {
        map_one(std::move(*kf));
      } else if (keyframes.push_drop_oldest(std::move(*kf))) {
        ++stats.keyframes_dropped;
        counters_.keyframes_dropped.fetch_add(1);
      }
    }
    if (on_result) on_result(result, pipeline_.last_frame());
    free_frames.push_drop_oldest(std::move(*frame));
  }
  frames.close();
  free_frames.close();
  capture.join();
  keyframes.close();  // the mapping thread drains what is queued, then ends
  if (mapping.joinable()) mapping.join();
  stats.frames_read = capture_stats.frames_read;
  stats.frames_skipped = capture_stats.frames_skipped;
  stats.frames_dropped = capture_stats.frames_dropped;
  stats.stopped = stop.load();
  stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace splatmap
