// The whole pipeline on the synthetic room (process(): tracking and mapping in turn).

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <optional>
#include <tuple>
#include <vector>

#include "core/eval/ate.hpp"
#include "core/pipeline/slam_pipeline.hpp"
#include "drivers/dataset/tum_source.hpp"
#include "drivers/synthetic/synthetic_source.hpp"
#include "tests/pipeline/pipeline_fixture.hpp"
#include "tests/support/data_dir.hpp"
#include "tests/support/pooled_pipeline.hpp"
#include "tests/support/slam_scenes.hpp"

namespace splatmap {
namespace {

SyntheticSource make_source(int frames) { return test::make_synthetic(false, frames); }

TEST(Pipeline, ShortSyntheticSequenceStaysUnderAteBound) {
  SyntheticSource source = make_source(45);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  Trajectory gt, est;
  RgbdFrame frame;
  int keyframes = 0;
  while (source.next(frame).status == ReadStatus::kFrame) {
    const FrameResult r = pipeline.process(frame);
    ASSERT_NE(r.state, TrackingState::kLost) << "frame " << r.index;
    keyframes += r.is_keyframe ? 1 : 0;
    gt.push_back({frame.t_s, *frame.T_w_c_gt});
    est.push_back({r.t_s, r.T_w_c});
  }
  const Result<AteResult> ate = compute_ate(gt, est, AteConfig{});
  ASSERT_TRUE(ate) << ate.error().to_string();
  // 45 frames = 1.5 s of hand-held motion, processed at 160x120.
  std::printf("ATE RMSE %.4f m over %zu frames, %d keyframes\n", ate->error_m.rmse, est.size(),
              keyframes);
  EXPECT_LT(ate->error_m.rmse, 0.01) << "ATE RMSE " << ate->error_m.rmse << " m";
  EXPECT_GE(keyframes, 45 / test::fast_pipeline_config().keyframes.max_interval);
  EXPECT_GT(pipeline.map_snapshot()->size(), 1000u);
}

// The border undistortion leaves (TUM fr1) has no data: tracking and mapping weigh it 0, and
// the first keyframe seeds nothing there (without this, missing-depth seeding filled it with
// black Gaussians that smeared into other views).
TEST(Pipeline, NothingIsSeededWhereTheSensorSawNothing) {
  SKIP_WITHOUT_DATA("tum_fr1_rpy_f200-299");
  auto src = TumSource::open({.path = test::data_path("tum_fr1_rpy_f200-299")});
  ASSERT_TRUE(src) << src.error().to_string();
  RgbdFrame frame;
  ASSERT_EQ((*src)->next(frame).status, ReadStatus::kFrame);
  ASSERT_FALSE(frame.no_data.empty());
  PipelineConfig config;
  config.mapping.max_iterations = 0;  // the seeds where they were born (the optimiser moves them)
  test::PooledPipeline pipeline(config);
  pipeline.process(frame);
  const ProcessedFrame& f = pipeline.last_frame();
  ASSERT_FALSE(f.no_data.empty());
  const int border = cv::countNonZero(f.no_data);
  EXPECT_GT(border, f.width() * f.height() / 50);
  for (int y = 0; y < f.height(); ++y) {
    for (int x = 0; x < f.width(); ++x) {
      if (f.no_data.at<uint8_t>(y, x) != 0) {
        ASSERT_EQ(f.weight.at<float>(y, x), 0.0f);
      }
    }
  }
  const std::shared_ptr<const GaussianMap> map = pipeline.map_snapshot();
  ASSERT_TRUE(map && map->size() > 1000);
  int in_border = 0;
  for (size_t i = 0; i < map->size(); ++i) {  // keyframe 0 is at the identity
    const float* m = &map->means()[3 * i];
    const int u = static_cast<int>(std::lround(f.camera.fx * m[0] / m[2] + f.camera.cx));
    const int v = static_cast<int>(std::lround(f.camera.fy * m[1] / m[2] + f.camera.cy));
    // Inside the border: the 3x3 pixels around the projection all without data (a seed stands
    // for a seed_pixel_stride block, so one next to the border may round into it).
    bool inside = true;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int uu = std::clamp(u + du, 0, f.width() - 1),
                  vv = std::clamp(v + dv, 0, f.height() - 1);
        inside = inside && f.no_data.at<uint8_t>(vv, uu) != 0;
      }
    }
    in_border += inside;
  }
  EXPECT_EQ(in_border, 0) << "of " << map->size() << " Gaussians, border " << border << " px";
}

// Each keyframe's FrameResult names its keyframe, and keyframe_pose() gives the pose mapping
// left it at: refined (moved) with mapping.lr_pose_*, except the first; without refinement the
// window's are tracking's and those that left the window are not kept.
TEST(Pipeline, KeyframePosesAreTheOnesMappingRefined) {
  auto run = [](double lr) {
    PipelineConfig config = test::fast_pipeline_config();
    config.mapping.window_size = 3;
    config.mapping.lr_pose_m = config.mapping.lr_pose_rad = lr;
    SyntheticSource source = make_source(30);
    test::PooledPipeline pipeline(config);
    std::vector<std::pair<int64_t, SE3>> tracked;
    RgbdFrame frame;
    while (source.next(frame).status == ReadStatus::kFrame) {
      const FrameResult r = pipeline.process(frame);
      EXPECT_EQ(r.is_keyframe, r.keyframe_id >= 0) << "frame " << r.index;
      if (r.is_keyframe) {
        if (!tracked.empty()) {
          EXPECT_EQ(r.keyframe_id, tracked.back().first + 1);
        }
        tracked.emplace_back(r.keyframe_id, r.T_w_c);
      }
    }
    EXPECT_GE(tracked.size(), 5u);
    int moved = 0, kept = 0;
    for (size_t k = 0; k < tracked.size(); ++k) {
      const std::optional<SE3> T = pipeline.keyframe_pose(tracked[k].first);
      if (!T) continue;
      ++kept;
      const double d = (tracked[k].second.inverse() * *T).log().norm();
      if (k == 0) {
        EXPECT_EQ(d, 0.0) << "the first keyframe moved";
      }
      moved += d > 0.0;
    }
    return std::make_pair(moved, kept);
  };
  const auto [moved_off, kept_off] = run(0.0);
  EXPECT_EQ(moved_off, 0);
  EXPECT_EQ(kept_off, 3);  // the window only
  const auto [moved_on, kept_on] = run(3e-4);
  EXPECT_GE(kept_on, 5);
  EXPECT_EQ(moved_on, kept_on - 1);  // all but the first
}

// SlamPipeline::final_refine: the config's count (per keyframe held) or an explicit one, in
// steps of 5 iterations, each published; a stop request ends it after the step it arrives in.
// On a lent pool larger than the mapping side's own (the service lends both sides' threads),
// the rasterizer grows its per-worker scratch and the refinement runs the same.
TEST(Pipeline, FinalRefinementRunsItsCountPublishesEachStepAndStops) {
  PipelineConfig config = test::fast_pipeline_config();
  config.mapping.final_refine_per_keyframe = 1.5;
  config.mapping.final_refine_budget_ms = 0.0;
  SyntheticSource source = make_source(30);
  test::PooledPipeline pipeline(config);
  RgbdFrame frame;
  while (source.next(frame).status == ReadStatus::kFrame) pipeline.process(frame);
  const size_t kept = pipeline.kept_keyframes();
  ASSERT_GE(kept, 4u);

  std::atomic<bool> stop{true};
  EXPECT_EQ(pipeline.final_refine(stop), 0);
  stop = false;
  int steps = 0;
  auto version = [&] {
    int64_t v = 0;
    pipeline.map_snapshot(&v);
    return v;
  };
  const int64_t v0 = version();
  EXPECT_EQ(pipeline.final_refine(stop, 7, [&] { ++steps; }), 7);
  EXPECT_EQ(steps, 2);
  EXPECT_EQ(version(), v0 + 2);
  EXPECT_EQ(pipeline.final_refine(stop), std::lround(1.5 * static_cast<double>(kept)));
  EXPECT_EQ(pipeline.final_refine(stop, 100, [&] { stop = true; }), 5);

  stop = false;
  ThreadPool larger(config.mapping_threads + 2);
  pipeline.pools.lend_mapping(larger);
  EXPECT_EQ(pipeline.final_refine(stop, 10), 10);
  pipeline.pools.return_mapping();
  EXPECT_FALSE(pipeline.map_snapshot()->validate().has_value());
  SyntheticSource more = make_source(32);
  for (int i = 0; i < 31; ++i) more.next(frame);
  EXPECT_NE(pipeline.process(frame).state, TrackingState::kLost);
}

// --oracle-poses (SlamPipeline::set_oracle_poses): keyframes are posed at the ground truth
// relative to the first frame, while each frame still reports the pose tracking found from the
// true history. Off, the keyframes carry tracking's poses, which are never exactly the truth.
TEST(Pipeline, OraclePosesMapAtTheGroundTruthAndReportTheTrackedPose) {
  auto run = [](bool oracle) {
    PipelineConfig config = test::fast_pipeline_config();
    config.mapping.window_size = 3;
    SyntheticSource source = make_source(30);
    test::PooledPipeline pipeline(config);
    pipeline.set_oracle_poses(oracle);
    RgbdFrame frame;
    std::optional<SE3> origin;
    std::vector<std::pair<int64_t, SE3>> keyframe_truth;  // (id, relative ground truth)
    double max_tracked_error_m = 0.0, min_tracked_error_m = 1e9;
    while (source.next(frame).status == ReadStatus::kFrame) {
      if (!origin) origin = frame.T_w_c_gt;
      const SE3 truth = origin->inverse() * *frame.T_w_c_gt;
      const FrameResult r = pipeline.process(frame);
      EXPECT_NE(r.state, TrackingState::kLost) << "frame " << r.index;
      if (r.is_keyframe) keyframe_truth.emplace_back(r.keyframe_id, truth);
      if (r.state != TrackingState::kTracking) continue;
      const double e = (truth.inverse() * r.T_w_c).translation().norm();
      max_tracked_error_m = std::max(max_tracked_error_m, e);
      min_tracked_error_m = std::min(min_tracked_error_m, e);
    }
    double max_keyframe_error = 0.0;
    int window = 0;
    for (const auto& [id, truth] : keyframe_truth) {
      const std::optional<SE3> T = pipeline.keyframe_pose(id);
      if (!T) continue;  // left the window
      ++window;
      max_keyframe_error = std::max(max_keyframe_error, (truth.inverse() * *T).log().norm());
    }
    EXPECT_EQ(window, 3);
    return std::make_tuple(max_keyframe_error, min_tracked_error_m, max_tracked_error_m);
  };
  const auto [kf_on, min_on, max_on] = run(true);
  EXPECT_LT(kf_on, 1e-9) << "keyframes not posed at the ground truth";
  EXPECT_GT(min_on, 0.0) << "the reported pose is the truth, not tracking's";
  EXPECT_LT(max_on, 0.005) << "tracking from the true history is off by more than 5 mm";
  const auto [kf_off, min_off, max_off] = run(false);
  EXPECT_GT(kf_off, 1e-6) << "without the oracle, keyframes carry tracking's poses";
}

TEST(Pipeline, FirstFrameInitialisesAtIdentity) {
  SyntheticSource source = make_source(2);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  RgbdFrame frame;
  ASSERT_EQ(source.next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(pipeline.map_snapshot(), nullptr);
  const FrameResult r = pipeline.process(frame);
  EXPECT_EQ(r.state, TrackingState::kInitializing);
  EXPECT_TRUE(r.is_keyframe);
  EXPECT_LT(r.T_w_c.log().norm(), 1e-12);
  ASSERT_NE(pipeline.map_snapshot(), nullptr);
  EXPECT_GT(pipeline.map_snapshot()->size(), 0u);
}

// Frames swapped for unrelated ones (the opposite side of the room, never mapped) are detected
// as lost, the map is not updated meanwhile, and tracking recovers when the real frames return.
TEST(Pipeline, SwappedFramesAreLostThenRecovered) {
  SyntheticSource source = make_source(40);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  RgbdFrame frame;
  SE3 T_gt0;
  for (int i = 0; i < 15; ++i) {
    ASSERT_EQ(source.next(frame).status, ReadStatus::kFrame);
    if (i == 0) T_gt0 = *frame.T_w_c_gt;
    ASSERT_NE(pipeline.process(frame).state, TrackingState::kLost) << "frame " << i;
  }
  const size_t map_before = pipeline.map_snapshot()->size();
  // Unrelated: the camera turned 180 degrees about the room's vertical axis, 1 m away.
  Vector6d xi = Vector6d::Zero();
  xi(4) = 3.14159;  // rotation about camera y (down): looking backwards
  const SE3 T_w_away = SyntheticSource::pose_at(0.5) * SE3::exp(xi);
  int lost = 0;
  for (int i = 0; i < 3; ++i) {
    source.render(T_w_away, frame.t_s + 0.033 * (i + 1), frame);
    frame.index += 1;
    const FrameResult r = pipeline.process(frame);
    lost += r.state == TrackingState::kLost ? 1 : 0;
    EXPECT_FALSE(r.is_keyframe);
  }
  EXPECT_EQ(lost, 3);
  EXPECT_EQ(pipeline.map_snapshot()->size(), map_before) << "map changed while lost";
  // The real stream continues (a few frames later).
  bool recovered = false;
  for (int i = 0; i < 10 && !recovered; ++i) {
    ASSERT_EQ(source.next(frame).status, ReadStatus::kFrame);
    const FrameResult r = pipeline.process(frame);
    if (r.state == TrackingState::kRecovered) {
      recovered = true;
      // The estimate's world frame is the first camera's.
      const SE3 err = (T_gt0.inverse() * *frame.T_w_c_gt).inverse() * r.T_w_c;
      EXPECT_LT(err.translation().norm(), 0.02);
    }
  }
  EXPECT_TRUE(recovered);
}

// Never lost forever: the stream shows something unrelated (the unmapped opposite side of the
// room, as if the camera were swapped or carried away) for 2 s, then goes on where it left off.
// Tracking is lost, a new map segment starts after tracking.reinit_after_s with poses still
// flowing, and when the real view returns, relocalisation against the kept map brings tracking
// back into the first map's frame, with the right pose.
TEST(Pipeline, UnrelatedFramesForTwoSecondsStartASegmentThenTrackingReturnsToTheMap) {
  constexpr int kBefore = 30, kAway = 60, kAfter = 60;  // frames at 30 Hz
  constexpr double kFrameS = 1.0 / 30.0;
  SyntheticSource source = make_source(kBefore + kAfter);
  test::PooledPipeline pipeline(test::fast_pipeline_config());
  Vector6d xi = Vector6d::Zero();
  xi(4) = 3.14159;  // about camera y (down): looking backwards
  const SE3 T_w_away = SyntheticSource::pose_at(0.5) * SE3::exp(xi);
  RgbdFrame frame;
  SE3 T_gt0;
  int new_segment_at = -1, recovered_at = -1;
  double max_err_m = 0.0;
  for (int i = 0; i < kBefore + kAway + kAfter; ++i) {
    const bool away = i >= kBefore && i < kBefore + kAway;
    if (away) {
      source.render(T_w_away, i * kFrameS, frame);
    } else {
      ASSERT_EQ(source.next(frame).status, ReadStatus::kFrame);
    }
    frame.index = i;
    frame.t_s = i * kFrameS;  // time goes on through the gap
    if (i == 0) T_gt0 = *frame.T_w_c_gt;
    const FrameResult r = pipeline.process(frame);
    if (i < kBefore) {
      ASSERT_NE(r.state, TrackingState::kLost) << "frame " << i;
    }
    if (r.state == TrackingState::kNewSegment) {
      EXPECT_EQ(new_segment_at, -1) << "a second new segment at frame " << i;
      new_segment_at = i;
      EXPECT_EQ(r.segment, 1);
    }
    if (i >= kBefore + kAway && r.state == TrackingState::kRecovered && recovered_at < 0) {
      recovered_at = i;
    }
    if (recovered_at >= 0) {
      EXPECT_EQ(r.segment, 0) << "frame " << i;
      EXPECT_NE(r.state, TrackingState::kLost) << "frame " << i;
      // The estimate's world frame is the first camera's.
      const SE3 err = (T_gt0.inverse() * *frame.T_w_c_gt).inverse() * r.T_w_c;
      max_err_m = std::max(max_err_m, err.translation().norm());
    }
  }
  std::printf(
      "new segment at frame %d, back in the first map at frame %d, max error since %.2f "
      "cm\n",
      new_segment_at, recovered_at, 100.0 * max_err_m);
  // reinit_after_s (1 s) after the last good frame, give or take a frame.
  EXPECT_NEAR(new_segment_at, kBefore + 30, 2);
  ASSERT_GE(recovered_at, kBefore + kAway);
  EXPECT_LE(recovered_at, kBefore + kAway + 30) << "not back within 1 s";
  EXPECT_LT(max_err_m, 0.02);
  EXPECT_EQ(pipeline.segments_started(), 1);
}

// The motion model at work: the synthetic room at 5 Hz (every 6th frame, 6-10 cm and a few
// degrees between frames) at the shipped defaults: every frame tracked, and the
// constant-velocity prediction lands far closer to the tracked pose than the last pose does
// (without prediction, or with a doubled velocity, the ratio is about 1: checked, README "Tests").
TEST(Pipeline, FastMotionIsTrackedWithTheShippedDefaults) {
  constexpr int kStep = 6;
  SyntheticSource source = make_source(300);
  test::PooledPipeline pipeline(PipelineConfig{});
  Trajectory gt, est;
  RgbdFrame frame;
  int lost = 0;
  std::vector<double> pred_err_m, step_m;
  for (int i = 0; source.next(frame).status == ReadStatus::kFrame; ++i) {
    if (i % kStep != 0) continue;
    const FrameResult r = pipeline.process(frame);
    lost += r.state == TrackingState::kLost || r.state == TrackingState::kNewSegment ? 1 : 0;
    if (r.state == TrackingState::kTracking && !est.empty()) {
      pred_err_m.push_back((r.T_w_predicted.inverse() * r.T_w_c).translation().norm());
      step_m.push_back((est.back().T_w_c.inverse() * r.T_w_c).translation().norm());
    }
    gt.push_back({frame.t_s, *frame.T_w_c_gt});
    est.push_back({r.t_s, r.T_w_c});
  }
  ASSERT_GT(pred_err_m.size(), 40u);
  std::sort(pred_err_m.begin(), pred_err_m.end());
  std::sort(step_m.begin(), step_m.end());
  const double pred = pred_err_m[pred_err_m.size() / 2], step = step_m[step_m.size() / 2];
  std::printf("5 Hz: median step %.2f cm, median prediction error %.2f cm\n", 100 * step,
              100 * pred);
  EXPECT_LT(pred, 0.4 * step);  // measured 0.22 (1.8 of 8.2 cm)
  const Result<AteResult> ate = compute_ate(gt, est, AteConfig{});
  ASSERT_TRUE(ate) << ate.error().to_string();
  std::printf("5 Hz: ATE RMSE %.3f cm over %zu frames, %d lost\n", 100.0 * ate->error_m.rmse,
              est.size(), lost);
  EXPECT_EQ(lost, 0);
  EXPECT_LT(ate->error_m.rmse, 0.05);
}

TEST(Pipeline, ConfigValidationNamesFields) {
  PipelineConfig c;
  c.tracking_threads = 0;
  ASSERT_TRUE(c.validate());
  EXPECT_NE(c.validate()->detail.find("tracking_threads"), std::string::npos);
  c = PipelineConfig{};
  c.keyframes.max_interval = 0;
  EXPECT_NE(c.validate()->detail.find("keyframes.max_interval"), std::string::npos);
  c = PipelineConfig{};
  c.tracking.lost_min_inlier_ratio = 1.5;
  EXPECT_NE(c.validate()->detail.find("tracking.lost_min_inlier_ratio"), std::string::npos);
  c = PipelineConfig{};
  c.processing.max_depth_m = 0.0;
  EXPECT_NE(c.validate()->detail.find("processing.max_depth_m"), std::string::npos);
  c = PipelineConfig{};
  c.map_budget.low_water = 0.95;  // above high_water 0.9
  ASSERT_TRUE(c.validate());
  EXPECT_EQ(c.validate()->detail,
            "map_budget.low_water must be in (0, map_budget.high_water), got 0.950000");
  c = PipelineConfig{};
  c.map_budget.max_gaussians = -1;
  EXPECT_NE(c.validate()->detail.find("map_budget.max_gaussians"), std::string::npos);
  c = PipelineConfig{};
  c.compaction.max_group_size = 1;
  EXPECT_NE(c.validate()->detail.find("compaction.max_group_size"), std::string::npos);
  c = PipelineConfig{};
  c.compaction.importance_weight = 2.0;
  EXPECT_NE(c.validate()->detail.find("compaction.importance_weight"), std::string::npos);
  EXPECT_FALSE(PipelineConfig{}.validate());
}

// --resume: a second pipeline continues from the first one's map and last pose. Its first frame
// is tracked against that map (no re-initialisation) and the rest of the sequence stays on the
// ground truth, in the first run's world frame.
TEST(Pipeline, ResumesFromASavedMapAndPose) {
  SyntheticSource source = make_source(40);
  RgbdFrame frame;
  SE3 T_w_c_last;
  double t_last = 0.0;
  std::shared_ptr<const GaussianMap> saved;
  {
    test::PooledPipeline first(test::fast_pipeline_config());
    for (int i = 0; i < 25; ++i) {
      ASSERT_EQ(source.next(frame).status, ReadStatus::kFrame);
      const FrameResult r = first.process(frame);
      T_w_c_last = r.T_w_c;
      t_last = r.t_s;
    }
    saved = first.map_snapshot();
  }
  ASSERT_NE(saved, nullptr);
  test::PooledPipeline second(test::fast_pipeline_config());
  second.resume(*saved, T_w_c_last, t_last);
  ASSERT_NE(second.map_snapshot(), nullptr);
  EXPECT_EQ(second.map_snapshot()->size(), saved->size());
  SE3 T_gt0;
  {  // the first run's world frame is its frame 0's camera: align ground truth the same way
    SyntheticSource again = make_source(1);
    RgbdFrame f0;
    ASSERT_EQ(again.next(f0).status, ReadStatus::kFrame);
    T_gt0 = *f0.T_w_c_gt;
  }
  while (source.next(frame).status == ReadStatus::kFrame) {
    const FrameResult r = second.process(frame);
    ASSERT_NE(r.state, TrackingState::kInitializing) << "frame " << r.index;
    ASSERT_NE(r.state, TrackingState::kLost) << "frame " << r.index;
    const SE3 gt_rel = T_gt0.inverse() * *frame.T_w_c_gt;
    EXPECT_LT((gt_rel.translation() - r.T_w_c.translation()).norm(), 0.02) << "frame " << r.index;
  }
}

}  // namespace
}  // namespace splatmap
