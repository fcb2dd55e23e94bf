#include <gtest/gtest.h>

#include <numbers>

#include "core/pipeline/keyframe_selector.hpp"

namespace splatmap {
namespace {

TrackingQuality good() {
  TrackingQuality q;
  q.inlier_ratio = 0.95;
  q.coverage = 1.0;
  q.overlap = 0.95;
  return q;
}

SE3 moved(double x_m, double yaw_deg = 0.0) {
  Vector6d xi = Vector6d::Zero();
  xi(0) = x_m;
  xi(4) = yaw_deg * std::numbers::pi / 180.0;
  return SE3::exp(xi);
}

TEST(KeyframeSelector, FirstFrameThenMaxInterval) {
  KeyframeConfig c;
  c.max_interval = 3;
  KeyframeSelector s(c);
  EXPECT_TRUE(s.select(SE3(), good()));
  EXPECT_FALSE(s.select(SE3(), good()));
  EXPECT_FALSE(s.select(SE3(), good()));
  EXPECT_TRUE(s.select(SE3(), good()));  // third frame after the keyframe
}

TEST(KeyframeSelector, MotionRotationAndOverlap) {
  KeyframeConfig c;
  c.max_interval = 100;
  KeyframeSelector s(c);
  ASSERT_TRUE(s.select(SE3(), good()));
  EXPECT_FALSE(s.select(moved(0.5 * c.max_translation_m), good()));
  EXPECT_TRUE(s.select(moved(1.5 * c.max_translation_m), good()));
  const SE3 base = moved(1.5 * c.max_translation_m);
  EXPECT_FALSE(s.select(base * moved(0.0, 0.5 * c.max_rotation_deg), good()));
  EXPECT_TRUE(s.select(base * moved(0.0, 1.5 * c.max_rotation_deg), good()));
  TrackingQuality low = good();
  low.overlap = c.min_overlap - 0.1;
  EXPECT_TRUE(s.select(base * moved(0.0, 1.5 * c.max_rotation_deg), low));
}

TEST(KeyframeSelector, ValidateNamesField) {
  KeyframeConfig c;
  EXPECT_FALSE(c.validate());
  c.min_overlap = 2.0;
  ASSERT_TRUE(c.validate());
  EXPECT_NE(c.validate()->detail.find("keyframes.min_overlap"), std::string::npos);
}

}  // namespace
}  // namespace splatmap
