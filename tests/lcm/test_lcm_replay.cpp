// Log-replay testing through the bus format: the SLAM pipeline (process(): deterministic) on a
// recorded-and-replayed synthetic sequence follows exactly the trajectory it follows on the
// live source, and builds exactly the same map.

#include <gtest/gtest.h>

#include "core/pipeline/slam_pipeline.hpp"
#include "drivers/synthetic/synthetic_source.hpp"
#include "service/bus/lcmlog_source.hpp"
#include "tests/lcm/lcm_test_util.hpp"
#include "tests/pipeline/pipeline_fixture.hpp"
#include "tests/support/pooled_pipeline.hpp"

namespace splatmap {
namespace {

std::vector<FrameResult> run_pipeline(FrameSource& source,
                                      std::shared_ptr<const GaussianMap>& map) {
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  std::vector<FrameResult> results;
  RgbdFrame frame;
  while (source.next(frame).status == ReadStatus::kFrame)
    results.push_back(pipeline.process(frame));
  map = pipeline.map_snapshot();
  return results;
}

TEST(LcmReplay, ReplayedLogGivesTheSameTrajectoryAndMap) {
  const std::filesystem::path path = test::temp_path("trajectory.lcmlog");
  {
    SyntheticSource source(test::small_synthetic(20));
    auto writer = bus::LcmLogWriter::open(path);
    ASSERT_TRUE(writer) << writer.error().to_string();
    RgbdFrame frame;
    while (source.next(frame).status == ReadStatus::kFrame) ASSERT_FALSE((*writer)->write(frame));
    ASSERT_FALSE((*writer)->close());
  }
  SyntheticSource live(test::small_synthetic(20));
  std::shared_ptr<const GaussianMap> live_map, replay_map;
  const std::vector<FrameResult> expected = run_pipeline(live, live_map);
  SourceConfig config;
  config.spec = "lcmlog:" + path.string();
  auto replay = bus::open_any_source(config);
  ASSERT_TRUE(replay) << replay.error().to_string();
  const std::vector<FrameResult> got = run_pipeline(**replay, replay_map);
  ASSERT_EQ(got.size(), 20u);
  ASSERT_EQ(got.size(), expected.size());
  int keyframes = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].index, expected[i].index);
    EXPECT_EQ(got[i].t_s, expected[i].t_s);
    EXPECT_EQ(got[i].state, expected[i].state) << "frame " << i;
    EXPECT_EQ(got[i].is_keyframe, expected[i].is_keyframe) << "frame " << i;
    EXPECT_EQ(got[i].map_size, expected[i].map_size) << "frame " << i;
    EXPECT_EQ(got[i].T_w_c.rotation().coeffs(), expected[i].T_w_c.rotation().coeffs()) << i;
    EXPECT_EQ(got[i].T_w_c.translation(), expected[i].T_w_c.translation()) << "frame " << i;
    keyframes += got[i].is_keyframe ? 1 : 0;
  }
  EXPECT_GE(keyframes, 2);  // mapping ran more than once, so the comparison covers it
  EXPECT_GT(got.back().T_w_c.translation().norm(), 0.0);
  ASSERT_TRUE(live_map && replay_map);
  test::expect_same_map(*replay_map, *live_map);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace splatmap
