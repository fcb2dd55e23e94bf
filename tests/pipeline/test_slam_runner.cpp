// The service's threads around the pipeline: async mapping, frame dropping for live sources,
// the stop flag and skipped frames.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "drivers/synthetic/synthetic_source.hpp"
#include "service/runtime/slam_runner.hpp"
#include "tests/pipeline/pipeline_fixture.hpp"
#include "tests/support/pooled_pipeline.hpp"
#include "tests/support/slam_scenes.hpp"
#include "tests/support/time_scale.hpp"

namespace splatmap {
namespace {

SyntheticSource make_source(int frames) { return test::make_synthetic(false, frames); }

/// Test stand-in for a flaky driver: every third frame of a synthetic stream is reported bad.
class FlakySource : public FrameSource {
 public:
  explicit FlakySource(int frames) : inner_(make_source(frames)) {}
  ReadResult next(RgbdFrame& frame) override {
    const ReadResult r = inner_.next(frame);
    if (r.status == ReadStatus::kFrame && ++n_ % 3 == 0) {
      return ReadResult::skipped(Error{ErrorCode::kCorruptImage, "test: bad frame"});
    }
    return r;
  }
  const SourceInfo& info() const override { return inner_.info(); }

 private:
  SyntheticSource inner_;
  int n_ = 0;
};

/// Runs `frames` synthetic frames through a SlamRunner with mapping on its own thread.
RunnerStats run_async(const PipelineConfig& config, int frames,
                      const SlamRunner::ResultCallback& on_result,
                      const SlamRunner::MappingCallback& on_mapped = {}) {
  SyntheticSource source = make_source(frames);
  test::PooledPipeline pipeline(config);
  RunnerConfig rc;
  rc.async_mapping = true;
  SlamRunner runner(pipeline, source, rc);
  std::atomic<bool> stop{false};
  return runner.run(stop, on_result, on_mapped);
}

TEST(SlamRunner, AsyncMappingTracksEveryFrameAndMapsKeyframes) {
  PipelineConfig config = test::fast_pipeline_config();
  config.tracking_threads = 1;
  config.mapping_threads = 1;
  int lost = 0;
  std::atomic<int> mapped{0};
  const RunnerStats s = run_async(
      config, 30,
      [&](const FrameResult& r, const ProcessedFrame&) {
        lost += r.state == TrackingState::kLost ? 1 : 0;
      },
      [&](const MappingResult&) { ++mapped; });
  EXPECT_EQ(s.frames_read, 30);
  EXPECT_EQ(s.frames_tracked, 30);
  EXPECT_EQ(s.frames_dropped, 0);
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(s.lost_frames, 0);
  // Keyframes are spaced by mapping throughput (at most one waits), so none is ever dropped.
  EXPECT_GE(s.keyframes, 2);
  EXPECT_EQ(s.keyframes_dropped, 0);
  EXPECT_EQ(s.keyframes_mapped, s.keyframes);
  EXPECT_EQ(mapped.load(), s.keyframes_mapped);
  EXPECT_FALSE(s.stopped);
}

TEST(SlamRunner, IdleMappingThreadRefinesTheWindowOnlyWhenAskedTo) {
  for (const bool idle_refine : {false, true}) {
    PipelineConfig config = test::fast_pipeline_config();
    config.mapping.idle_refine = idle_refine;
    int lost = 0;
    int64_t version_at_last_keyframe = 0;
    int64_t versions_after = 0;  // publications between keyframes (idle refinement)
    const RunnerStats s = run_async(config, 30, [&](const FrameResult& r, const ProcessedFrame&) {
      lost += r.state == TrackingState::kLost ? 1 : 0;
      if (r.is_keyframe) version_at_last_keyframe = r.map_version;
      versions_after = std::max(versions_after, r.map_version - version_at_last_keyframe);
      // Slow tracking, so mapping idles (longer in a slower build: time_scale.hpp).
      std::this_thread::sleep_for(test::scaled(std::chrono::milliseconds(40)));
    });
    const std::string what = idle_refine ? "idle_refine" : "no idle_refine";
    EXPECT_EQ(lost, 0) << what;
    EXPECT_EQ(s.keyframes_dropped, 0) << what;
    EXPECT_EQ(s.keyframes_mapped, s.keyframes) << what;  // a waiting keyframe still goes first
    if (idle_refine) {
      EXPECT_GT(s.idle_iterations, 10) << what;
      EXPECT_GT(versions_after, 2) << what;  // each idle iteration reaches tracking
    } else {
      EXPECT_EQ(s.idle_iterations, 0) << what;
    }
  }
}

TEST(SlamRunner, LiveSourceDropsFramesWhenTrackingFallsBehind) {
  SyntheticSource source = make_source(40);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  RunnerConfig rc;
  rc.drop_frames = true;
  rc.frame_queue = 1;
  SlamRunner runner(pipeline, source, rc);
  std::atomic<bool> stop{false};
  const RunnerStats s = runner.run(stop, [](const FrameResult&, const ProcessedFrame&) {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // a slow consumer
  });
  EXPECT_EQ(s.frames_read, 40);
  EXPECT_GT(s.frames_dropped, 0);
  EXPECT_EQ(s.frames_tracked + s.frames_dropped, s.frames_read);
}

TEST(SlamRunner, StopFlagAndSkippedFrames) {
  FlakySource source(60);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  SlamRunner runner(pipeline, source, RunnerConfig{});
  std::atomic<bool> stop{false};
  int skips = 0;
  const RunnerStats s = runner.run(
      stop,
      [&](const FrameResult&, const ProcessedFrame&) {
        if (pipeline.map_snapshot() && pipeline.map_snapshot()->size() > 0) stop = true;
      },
      {},
      [&](int64_t, const Error& e) {
        ++skips;
        EXPECT_EQ(e.code, ErrorCode::kCorruptImage);
      });
  EXPECT_TRUE(s.stopped);
  EXPECT_LT(s.frames_tracked, 10);
  EXPECT_EQ(s.frames_skipped, skips);
}

TEST(SlamRunner, MaxFramesAndSkipsAreCounted) {
  FlakySource source(30);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  RunnerConfig rc;
  rc.max_frames = 12;
  SlamRunner runner(pipeline, source, rc);
  std::atomic<bool> stop{false};
  const RunnerStats s = runner.run(stop, {});
  EXPECT_EQ(s.frames_read, 12);
  EXPECT_EQ(s.frames_tracked, 12);
  EXPECT_EQ(s.frames_skipped, 5);  // every third of the 17 frames read to deliver 12
  EXPECT_EQ(s.lost_frames, 0);
}

}  // namespace
}  // namespace splatmap
