// SyntheticSource as a FrameSource: stream shape, determinism, configuration errors.
#include <gtest/gtest.h>

#include <string>

#include "synthetic_test_util.hpp"

namespace splatmap {
namespace {

bool same_bytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         (a.empty() || cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0);
}

TEST(SyntheticSource, InfoDescribesTheStream) {
  SyntheticConfig config;
  config.num_frames = 7;
  config.rate_hz = 15.0;
  SyntheticSource source(config);
  const SourceInfo& info = source.info();
  EXPECT_EQ(info.name, "synthetic");
  EXPECT_EQ(info.num_frames, 7);
  EXPECT_DOUBLE_EQ(info.nominal_rate_hz, 15.0);
  EXPECT_TRUE(info.has_ground_truth);
  EXPECT_EQ(info.camera.width, 640);
  EXPECT_EQ(info.camera.height, 480);
  EXPECT_DOUBLE_EQ(info.camera.fx, 525.0);
  EXPECT_DOUBLE_EQ(info.camera.cy, 239.5);
}

TEST(SyntheticSource, DeliversNumFramesThenEnd) {
  SyntheticConfig config;
  config.num_frames = 4;
  config.rate_hz = 20.0;
  SyntheticSource source(config);
  RgbdFrame f;
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(source.next(f).status, ReadStatus::kFrame) << i;
    EXPECT_EQ(f.index, i);
    EXPECT_DOUBLE_EQ(f.t_s, i / 20.0);
    ASSERT_TRUE(f.T_w_c_gt.has_value());
    EXPECT_LT((f.T_w_c_gt->inverse() * SyntheticSource::pose_at(f.t_s)).log().norm(), 1e-12);
  }
  EXPECT_EQ(source.next(f).status, ReadStatus::kEnd);
  EXPECT_EQ(source.next(f).status, ReadStatus::kEnd);
  EXPECT_EQ(source.stats().frames_delivered, 4);
  EXPECT_EQ(source.stats().frames_skipped, 0);
}

TEST(SyntheticSource, FramesHaveTheDocumentedLayout) {
  SyntheticConfig config;
  config.num_frames = 1;
  config.camera.width = 320;
  config.camera.height = 200;
  config.camera.fx = config.camera.fy = 262.5;
  config.camera.cx = 159.5;
  config.camera.cy = 99.5;
  SyntheticSource source(config);
  RgbdFrame f;
  ASSERT_EQ(source.next(f).status, ReadStatus::kFrame);
  EXPECT_FALSE(validate_frame(f).has_value());
  EXPECT_EQ(f.rgb.type(), CV_8UC3);
  EXPECT_EQ(f.depth_m.type(), CV_32FC1);
  EXPECT_EQ(f.width(), 320);
  EXPECT_EQ(f.height(), 200);
  EXPECT_TRUE(f.mask.empty()) << "no moving object, no mask";
  double lo = 0, hi = 0;
  cv::minMaxLoc(f.depth_m, &lo, &hi);
  EXPECT_GT(lo, 0.1) << "noise-free depth is valid everywhere";
  EXPECT_LT(hi, 9.0) << "the room is about 6 x 5 x 3 m";
}

TEST(SyntheticSource, SameConfigGivesIdenticalBytes) {
  SyntheticConfig config;
  config.num_frames = 3;
  config.moving_object = true;
  config.depth_noise = true;
  SyntheticSource a(config), b(config);
  config.num_threads = 3;  // thread count must not change a single byte
  SyntheticSource c(config);
  const auto fa = test::read_frames(a, 3), fb = test::read_frames(b, 3),
             fc = test::read_frames(c, 3);
  ASSERT_EQ(fa.size(), 3u);
  for (size_t i = 0; i < fa.size(); ++i) {
    EXPECT_TRUE(same_bytes(fa[i].rgb, fb[i].rgb)) << i;
    EXPECT_TRUE(same_bytes(fa[i].depth_m, fb[i].depth_m)) << i;
    EXPECT_TRUE(same_bytes(fa[i].mask, fb[i].mask)) << i;
    EXPECT_TRUE(same_bytes(fa[i].rgb, fc[i].rgb)) << i;
    EXPECT_TRUE(same_bytes(fa[i].depth_m, fc[i].depth_m)) << i;
  }
}

TEST(SyntheticSource, SeedChangesTexturesButNotGeometry) {
  SyntheticConfig config;
  config.num_frames = 1;
  SyntheticSource a(config);
  config.seed = 2;
  SyntheticSource b(config);
  const auto fa = test::read_frames(a, 1), fb = test::read_frames(b, 1);
  EXPECT_FALSE(same_bytes(fa[0].rgb, fb[0].rgb));
  EXPECT_TRUE(same_bytes(fa[0].depth_m, fb[0].depth_m));
}

TEST(SyntheticSource, RenderAtAnyPoseFillsTheFrame) {
  SyntheticConfig config;
  config.moving_object = true;
  SyntheticSource source(config);
  RgbdFrame f;
  f.index = 42;
  const SE3 T_w_c = SyntheticSource::pose_at(1.234);
  source.render(T_w_c, 2.5, f);
  EXPECT_FALSE(validate_frame(f).has_value());
  EXPECT_EQ(f.index, 42) << "render() leaves the index alone";
  EXPECT_DOUBLE_EQ(f.t_s, 2.5);
  ASSERT_TRUE(f.T_w_c_gt.has_value());
  EXPECT_LT((f.T_w_c_gt->inverse() * T_w_c).log().norm(), 1e-12);
  EXPECT_EQ(f.mask.type(), CV_8UC1);
}

TEST(SyntheticConfig, DefaultsValidate) { EXPECT_FALSE(SyntheticConfig{}.validate().has_value()); }

TEST(SyntheticConfig, ErrorsNameTheField) {
  struct Case {
    void (*breaks)(SyntheticConfig&);
    std::string expected;
  };
  const Case cases[] = {
      {[](SyntheticConfig& c) { c.num_frames = 0; }, "synthetic.num_frames must be >= 1, got 0"},
      {[](SyntheticConfig& c) { c.rate_hz = 0.0; }, "synthetic.rate_hz"},
      {[](SyntheticConfig& c) { c.num_threads = 0; }, "synthetic.num_threads must be >= 1, got 0"},
      {[](SyntheticConfig& c) { c.camera.fx = -1.0; }, "synthetic.camera.fx"},
      {[](SyntheticConfig& c) { c.camera.width = 0; }, "synthetic.camera.width"},
      {[](SyntheticConfig& c) { c.camera.distortion[0] = 0.1; }, "synthetic.camera.distortion"},
      {[](SyntheticConfig& c) { c.max_range_m = 0.0; }, "synthetic.max_range_m"},
      {[](SyntheticConfig& c) { c.edge_jump_rel = -1.0; }, "synthetic.edge_jump_rel"},
      {[](SyntheticConfig& c) { c.grazing_cos_min = 1.0; }, "synthetic.grazing_cos_min"},
      {[](SyntheticConfig& c) { c.dropout_blobs = -1; }, "synthetic.dropout_blobs"},
      {[](SyntheticConfig& c) { c.dropout_radius_px = 0.5; }, "synthetic.dropout_radius_px"},
      {[](SyntheticConfig& c) { c.color_noise_sigma = -0.1; }, "synthetic.color_noise_sigma"},
      {[](SyntheticConfig& c) { c.disparity_baseline_m = 0.0; }, "synthetic.disparity_baseline_m"},
      {[](SyntheticConfig& c) { c.disparity_step_px = 0.0; }, "synthetic.disparity_step_px"},
  };
  for (const Case& c : cases) {
    SyntheticConfig config;
    c.breaks(config);
    const Status s = config.validate();
    ASSERT_TRUE(s.has_value()) << c.expected;
    EXPECT_EQ(s->code, ErrorCode::kInvalidArgument);
    EXPECT_NE(s->detail.find(c.expected), std::string::npos) << s->detail;
  }
}

}  // namespace
}  // namespace splatmap
