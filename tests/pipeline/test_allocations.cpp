// No heap allocation per tracked frame in steady state: the shipped pipeline defaults on the
// default source (the synthetic room), allocations of the whole process counted over 100 frames
// after warm-up (tests/support/alloc_hook.cpp replaces malloc in this binary), and on the pose
// publish path. SPLATMAP_ALLOC_TRACE=1 prints a backtrace of the first allocations counted.

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "core/pipeline/slam_pipeline.hpp"
#include "service/bus/dds_bus.hpp"
#include "service/bus/dds_convert.hpp"
#include "service/bus/lcm_bus.hpp"
#include "service/daemon/publisher.hpp"
#include "tests/bus/dds_test_support.hpp"
#include "tests/support/alloc_hook.hpp"
#include "tests/support/pooled_pipeline.hpp"
#include "tests/support/slam_scenes.hpp"

namespace splatmap {
namespace {

TEST(Allocations, TrackingAllocatesNothingPerFrameInSteadyState) {
  // Steady state: between map updates a tracked frame allocates nothing, except when its view
  // needs more than any view before (more tile entries, more visible Gaussians): those buffers
  // then double (core/common/buffers.hpp, std::vector::resize), so it happens a few times in a
  // run, not per frame (measured: 0 or 1 such frame of the 60 here, 17 blocks each time). The
  // first frame on a new map may grow the buffers sized by the map in the same way; a keyframe
  // copies the prepared frame for the mapper (5 images of 2 blocks each, plus the pose list's
  // growth). Both are bounded per keyframe.
  constexpr int kWarmup = 60, kFrames = 100;
  constexpr int64_t kPerKeyframe = 12, kGrowthPerKeyframe = 2;
  constexpr int kMaxGrowthFrames = 2;  // frames on an unchanged map that allocate at all
  SyntheticSource source = test::make_synthetic(false, kWarmup + kFrames);
  std::vector<RgbdFrame> frames(kWarmup + kFrames);
  for (RgbdFrame& f : frames) ASSERT_EQ(source.next(f).status, ReadStatus::kFrame);

  test::PooledPipeline pipeline{PipelineConfig{}};
  int64_t version = 0;
  for (int i = 0; i < kWarmup; ++i) version = pipeline.process(frames[i]).map_version;

  int64_t same_map = 0, new_map = 0, keyframe_allocs = 0, mapping_allocs = 0;
  int keyframes = 0, lost = 0, new_map_frames = 0, growth_frames = 0;
  for (int i = kWarmup; i < kWarmup + kFrames; ++i) {
    test::trace_allocations(getenv("SPLATMAP_ALLOC_TRACE") ? 3 : 0);
    FrameResult r;
    int64_t n = 0;
    {
      test::AllocationWindow window;
      r = pipeline.track(frames[i]);
      n = window.count();
    }
    lost += r.state == TrackingState::kLost ? 1 : 0;
    if (r.is_keyframe) {
      ++keyframes;
      keyframe_allocs += n;
    } else if (r.map_version != version) {
      ++new_map_frames;
      new_map += n;
    } else {
      same_map += n;
      growth_frames += n != 0 ? 1 : 0;
      if (n != 0) std::printf("frame %d: %lld allocations\n", i, static_cast<long long>(n));
    }
    version = r.map_version;
    if (r.is_keyframe) {
      std::optional<Keyframe> kf = pipeline.take_keyframe();
      ASSERT_TRUE(kf);
      test::trace_allocations(0);
      test::AllocationWindow window;
      pipeline.map(std::move(*kf));
      mapping_allocs += window.count();
    }
  }
  std::printf(
      "%d frames, %zu Gaussians at the end: %lld allocations in track() on %d frames "
      "on an unchanged map, %lld on %d first frames on a new map, %lld on %d keyframes; "
      "%lld in map() (%.0f per keyframe); %d lost\n",
      kFrames, pipeline.map_snapshot()->size(), static_cast<long long>(same_map),
      kFrames - keyframes - new_map_frames, static_cast<long long>(new_map), new_map_frames,
      static_cast<long long>(keyframe_allocs), keyframes, static_cast<long long>(mapping_allocs),
      keyframes > 0 ? static_cast<double>(mapping_allocs) / keyframes : 0.0, lost);
  EXPECT_EQ(lost, 0);
  EXPECT_GT(keyframes, 10);
  EXPECT_LE(growth_frames, kMaxGrowthFrames) << same_map << " allocations";
  EXPECT_LE(new_map, kGrowthPerKeyframe * keyframes);
  EXPECT_LE(keyframe_allocs, kPerKeyframe * keyframes);
}

// The pose path, per tracked frame: the tracking thread's Publisher::pose() (a ring slot, no
// allocation), then on the publisher thread each bus's send. Those sends are counted on the
// calling thread, after 50 warm-up poses; what the libraries allocate is bounded per pose and
// reported.
TEST(Allocations, PosePathAllocatesNothingOnTheTrackingThread) {
  test::use_loopback_dds();
  bus::DdsConfig dds_config;
  dds_config.domain_id = 77;
  auto dds = bus::DdsBus::open(dds_config);
  ASSERT_TRUE(dds) << dds.error().to_string();
  bus::LcmConfig lcm_config;
  lcm_config.url = "memq://";
  auto lcm = bus::LcmBus::open(lcm_config);
  ASSERT_TRUE(lcm) << lcm.error().to_string();

  bus::PoseMessage pose;
  pose.state = TrackingState::kTracking;
  auto next = [&pose] {
    ++pose.frame_index;
    pose.t_s += 1.0 / 30.0;
    return pose;
  };
  // A subscriber that keeps the latest pose (a KEEP_ALL reader that never takes would make
  // Cyclone allocate 2 blocks per pose for its growing cache: measured).
  const dds_entity_t peer = dds_create_participant(dds_config.domain_id, nullptr, nullptr);
  ASSERT_GT(peer, 0);
  ASSERT_GT(test::create_reader(peer, &geometry_msgs_msg_dds__PoseStamped__desc,
                                dds_config.pose_topic, false, 1),
            0);
  constexpr int kWarmup = 50, kPoses = 100;
  for (int i = 0; i < kWarmup; ++i) {
    ASSERT_FALSE((*dds)->publish_pose(next()));
    ASSERT_FALSE((*lcm)->publish_pose(next()));
  }
  int64_t dds_allocs = 0, lcm_allocs = 0;
  test::trace_allocations(getenv("SPLATMAP_ALLOC_TRACE") ? 3 : 0);
  for (int i = 0; i < kPoses; ++i) {
    const bus::PoseMessage m = next();
    test::AllocationWindow window(test::AllocationWindow::Scope::kThisThread);
    ASSERT_FALSE((*dds)->publish_pose(m));
    dds_allocs += window.count();
    const int64_t before = window.count();
    ASSERT_FALSE((*lcm)->publish_pose(m));
    lcm_allocs += window.count() - before;
  }

  BusSink<bus::DdsBus> dds_sink("dds", **dds);
  BusSink<bus::LcmBus> lcm_sink("lcm", **lcm);
  int64_t enqueue_allocs = 0;
  {
    Publisher publisher({&dds_sink, &lcm_sink}, 64, [](std::string_view, const Error&) {});
    for (int i = 0; i < kWarmup; ++i) publisher.pose(next());
    for (int i = 0; i < kPoses; ++i) {
      const bus::PoseMessage m = next();
      test::AllocationWindow window(test::AllocationWindow::Scope::kThisThread);
      publisher.pose(m);
      enqueue_allocs += window.count();
    }
    publisher.stop();
    EXPECT_EQ(publisher.errors(), 0);
  }
  dds_delete(peer);
  std::printf(
      "%d poses: %lld allocations enqueuing, %lld in DdsBus::publish_pose, %lld in "
      "LcmBus::publish_pose\n",
      kPoses, static_cast<long long>(enqueue_allocs), static_cast<long long>(dds_allocs),
      static_cast<long long>(lcm_allocs));
  EXPECT_EQ(enqueue_allocs, 0);
  EXPECT_EQ(dds_allocs, 0);
  EXPECT_EQ(lcm_allocs, 0);
}

}  // namespace
}  // namespace splatmap
