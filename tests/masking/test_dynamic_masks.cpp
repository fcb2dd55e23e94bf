// Each DynaLite mask on its own (dynamic_masks.hpp): dilation (Eq. 2), visibility, geometric
// consistency with the union strategy (Eqs. 3-5, corrected), the circuit breaker and the
// decoupled fusion (Eqs. 6, 7, 13); the keyframe history.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/masking/dynamic_masks.hpp"
#include "core/masking/keyframe_history.hpp"

namespace splatmap {
namespace {

constexpr int kW = 80;
constexpr int kH = 60;

PinholeCamera test_camera() {
  PinholeCamera c;
  c.fx = c.fy = 60.0;
  c.cx = (kW - 1) / 2.0;
  c.cy = (kH - 1) / 2.0;
  c.width = kW;
  c.height = kH;
  return c;
}

/// A fronto-parallel wall at wall_m, optionally a box of depth box_m over `box` (pixels).
ProcessedFrame wall_frame(double wall_m, cv::Rect box = {}, double box_m = 0.0) {
  ProcessedFrame f;
  f.camera = test_camera();
  f.rgb = cv::Mat(kH, kW, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  f.gray = cv::Mat(kH, kW, CV_32FC1, cv::Scalar(0.5));
  f.depth_m = cv::Mat(kH, kW, CV_32FC1, cv::Scalar(wall_m));
  if (box.area() > 0) f.depth_m(box).setTo(box_m);
  f.weight = cv::Mat::ones(kH, kW, CV_32FC1);
  return f;
}

int count_dynamic(const cv::Mat& m) { return cv::countNonZero(m < 0.5f); }

TEST(DynamicMasks, DilationGrowsEachDynamicPixelToTheKernel) {
  cv::Mat m = cv::Mat::ones(kH, kW, CV_32FC1);
  m.at<float>(30, 40) = 0.0f;
  cv::Mat out;
  dilate_dynamic(m, 2, out);
  EXPECT_EQ(count_dynamic(out), 25);  // (2 r + 1)^2
  EXPECT_EQ(out.at<float>(28, 38), 0.0f);
  EXPECT_EQ(out.at<float>(27, 40), 1.0f);
  dilate_dynamic(m, 0, out);
  EXPECT_EQ(count_dynamic(out), 1);
  // At the border the kernel is clipped; nothing outside the kernel changes.
  m.setTo(1.0f);
  m.at<float>(0, 0) = 0.0f;
  dilate_dynamic(m, 3, m);  // in place
  EXPECT_EQ(count_dynamic(m), 16);
}

TEST(DynamicMasks, VisibilityKeepsOpacityAboveTheThreshold) {
  cv::Mat alpha(1, 4, CV_32FC1);
  alpha.at<float>(0) = 0.1f;
  alpha.at<float>(1) = 0.2f;
  alpha.at<float>(2) = 0.21f;
  alpha.at<float>(3) = 1.0f;
  cv::Mat vis;
  visibility_mask(alpha, 0.2, vis);
  EXPECT_EQ(vis.at<float>(0), 0.0f);
  EXPECT_EQ(vis.at<float>(1), 0.0f);  // strictly above
  EXPECT_EQ(vis.at<float>(2), 1.0f);
  EXPECT_EQ(vis.at<float>(3), 1.0f);
}

TEST(DynamicMasks, GeometricMaskFlagsWhatTheReferencesSeeThrough) {
  const cv::Rect box(30, 20, 12, 10);
  const ProcessedFrame ref = wall_frame(3.0);
  const ProcessedFrame cur = wall_frame(3.0, box, 1.5);  // something stands 1.5 m in front
  const SE3 pose = SE3::identity();
  const DepthView refs[] = {{&ref, pose}};
  cv::Mat geo;
  const int64_t n = geometric_mask(cur, pose, refs, 0.15, geo);
  EXPECT_EQ(n, box.area());
  EXPECT_EQ(count_dynamic(geo(box)), box.area());
  // A static scene is static; no reference means nothing can be checked.
  EXPECT_EQ(geometric_mask(ref, pose, refs, 0.15, geo), 0);
  EXPECT_EQ(geometric_mask(cur, pose, {}, 0.15, geo), 0);
}

TEST(DynamicMasks, GeometricMaskAbstainsOnOcclusionAndUnseenPixels) {
  const cv::Rect box(30, 20, 12, 10);
  // The reference saw the person in front of the wall; the current frame sees the wall behind:
  // the reference observes something nearer, which is occlusion, not motion (Eq. 4's |.| would
  // flag it and keep the revealed wall out of the map).
  const ProcessedFrame ref = wall_frame(3.0, box, 1.5);
  const ProcessedFrame cur = wall_frame(3.0);
  const DepthView refs[] = {{&ref, SE3::identity()}};
  cv::Mat geo;
  EXPECT_EQ(geometric_mask(cur, SE3::identity(), refs, 0.15, geo), 0);
  // Pixels outside every reference's view or over its depth holes stay static.
  ProcessedFrame holes = wall_frame(3.0);
  holes.depth_m.setTo(0.0f);
  const DepthView none[] = {{&holes, SE3::identity()}};
  const ProcessedFrame moved = wall_frame(3.0, box, 1.5);
  EXPECT_EQ(geometric_mask(moved, SE3::identity(), none, 0.15, geo), 0);
}

TEST(DynamicMasks, GeometricMaskUnionNeedsOneConsistentReference) {
  const cv::Rect box(30, 20, 12, 10);
  const ProcessedFrame cur = wall_frame(3.0, box, 1.5);
  const ProcessedFrame saw_wall = wall_frame(3.0);
  const ProcessedFrame saw_box = wall_frame(3.0, box, 1.5);  // the box was there in this one
  const DepthView both[] = {{&saw_wall, SE3::identity()}, {&saw_box, SE3::identity()}};
  cv::Mat geo;
  EXPECT_EQ(geometric_mask(cur, SE3::identity(), both, 0.15, geo), 0);
  // Within tau_geo is consistent, beyond it is not.
  const ProcessedFrame near = wall_frame(3.0, box, 1.5 + 0.1);
  const ProcessedFrame far = wall_frame(3.0, box, 1.5 + 0.2);
  const DepthView r_near[] = {{&near, SE3::identity()}};
  const DepthView r_far[] = {{&far, SE3::identity()}};
  EXPECT_EQ(geometric_mask(cur, SE3::identity(), r_near, 0.15, geo), 0);
  EXPECT_EQ(geometric_mask(cur, SE3::identity(), r_far, 0.15, geo), box.area());
}

TEST(DynamicMasks, GeometricMaskWarpsThroughThePoses) {
  // The reference camera stands 0.5 m to the right: the same wall, seen through a warp.
  const cv::Rect box(30, 20, 12, 10);
  const ProcessedFrame cur = wall_frame(3.0, box, 1.5);
  const ProcessedFrame ref = wall_frame(3.0);
  const SE3 T_w_ref = SE3::exp((Vector6d() << 0.5, 0, 0, 0, 0, 0).finished());
  const DepthView refs[] = {{&ref, T_w_ref}};
  cv::Mat geo;
  const int64_t n = geometric_mask(cur, SE3::identity(), refs, 0.15, geo);
  // The box is flagged where the shifted reference sees the wall; the wall is never flagged.
  EXPECT_GT(n, box.area() / 2);
  EXPECT_EQ(count_dynamic(geo) - count_dynamic(geo(box)), 0);
}

TEST(DynamicMasks, DecoupledMasksEachLeaveOutTheirOwnCues) {
  const cv::Rect person(5, 5, 10, 10);  // in the semantic prior
  const cv::Rect box(40, 20, 12, 10);   // geometrically inconsistent only
  const cv::Rect thin(60, 40, 10, 10);  // the map renders it thinly
  ProcessedFrame cur = wall_frame(3.0, box, 1.5);
  cur.weight(person).setTo(0.0f);
  const ProcessedFrame ref = wall_frame(3.0);
  const DepthView refs[] = {{&ref, SE3::identity()}};
  cv::Mat alpha = cv::Mat::ones(kH, kW, CV_32FC1);
  alpha(thin).setTo(0.1f);
  MaskingConfig config;
  KeyframeMasks m;
  make_keyframe_masks(cur, SE3::identity(), alpha, refs, 0.5, config, m);
  EXPECT_FALSE(m.breaker_tripped);
  // M_expand = sem . geo; M_map = sem . geo . vis(tau_map); M_back = sem . vis(tau_map).
  EXPECT_EQ(count_dynamic(m.expand), person.area() + box.area());
  EXPECT_EQ(count_dynamic(m.map), person.area() + box.area() + thin.area());
  EXPECT_EQ(count_dynamic(m.back), person.area() + thin.area());
  EXPECT_EQ(count_dynamic(m.expand(thin)), 0);  // expansion seeds where the map is thin
  EXPECT_NEAR(m.masked_fraction,
              static_cast<double>(person.area() + box.area() + thin.area()) / (kW * kH), 1e-9);
  // Without decoupling every stage takes M_track = sem . vis(tau_track).
  config.decoupled = false;
  make_keyframe_masks(cur, SE3::identity(), alpha, refs, 0.5, config, m);
  for (const cv::Mat* mask : {&m.expand, &m.map, &m.back}) {
    EXPECT_EQ(count_dynamic(*mask), person.area() + thin.area());
  }
  // Disabled: nothing is masked, not even the prior.
  config = MaskingConfig{};
  config.enabled = false;
  make_keyframe_masks(cur, SE3::identity(), alpha, refs, 0.5, config, m);
  for (const cv::Mat* mask : {&m.expand, &m.map, &m.back}) EXPECT_EQ(count_dynamic(*mask), 0);
  // ... but where the sensor saw nothing.
  cur.no_data = cv::Mat::zeros(kH, kW, CV_8UC1);
  cur.no_data(thin).setTo(255);
  make_keyframe_masks(cur, SE3::identity(), alpha, refs, 0.5, config, m);
  for (const cv::Mat* mask : {&m.expand, &m.map, &m.back}) {
    EXPECT_EQ(count_dynamic(*mask), thin.area());
  }
}

TEST(DynamicMasks, CircuitBreakerDropsTheGeometricMaskWhenMostOfTheViewIsFlagged) {
  const cv::Rect most(0, 0, kW, kH * 6 / 10);  // 60 % of the view
  const ProcessedFrame cur = wall_frame(3.0, most, 1.0);
  const ProcessedFrame ref = wall_frame(3.0);
  const DepthView refs[] = {{&ref, SE3::identity()}};
  MaskingConfig config;
  KeyframeMasks m;
  make_keyframe_masks(cur, SE3::identity(), cv::Mat(), refs, 0.5, config, m);
  EXPECT_NEAR(m.geometric_dynamic_fraction, 0.6, 1e-9);
  EXPECT_TRUE(m.breaker_tripped);
  EXPECT_EQ(count_dynamic(m.expand), 0);  // mapping is not starved
  EXPECT_EQ(count_dynamic(m.map), 0);
  config.tau_break = 0.7;  // below the threshold the geometric mask stands
  make_keyframe_masks(cur, SE3::identity(), cv::Mat(), refs, 0.5, config, m);
  EXPECT_FALSE(m.breaker_tripped);
  EXPECT_EQ(count_dynamic(m.expand), most.area());
}

TEST(DynamicMasks, IouOfTheDynamicRegions) {
  cv::Mat a = cv::Mat::ones(10, 10, CV_32FC1), b = a.clone();
  EXPECT_TRUE(std::isnan(dynamic_iou(a, b)));
  a(cv::Rect(0, 0, 4, 5)).setTo(0.0f);  // 20 px
  b(cv::Rect(2, 0, 4, 5)).setTo(0.0f);  // 20 px, 10 shared
  EXPECT_NEAR(dynamic_iou(a, b), 10.0 / 30.0, 1e-12);
}

TEST(KeyframeHistory, KeepsAUniformSampleWithinItsCapacity) {
  KeyframeHistory history(4, 3);
  const ProcessedFrame f = wall_frame(2.5);
  cv::Mat back = cv::Mat::ones(kH, kW, CV_32FC1);
  back(cv::Rect(0, 0, 10, 10)).setTo(0.0f);
  for (int i = 0; i < 40; ++i) history.offer(i, f, SE3::identity(), back);
  ASSERT_EQ(history.size(), 4u);
  std::set<int64_t> ids;
  ProcessedFrame loaded;
  SE3 pose;
  for (size_t i = 0; i < history.size(); ++i) {
    history.load(i, loaded, &pose);
    ids.insert(loaded.index);
  }
  EXPECT_EQ(ids.size(), 4u);
  EXPECT_GT(*ids.rbegin(), 4);  // later keyframes replaced early ones
  // 8-bit colour, millimetre depth, the mask: what the backtracking loss needs.
  EXPECT_NEAR(loaded.rgb.at<cv::Vec3f>(30, 30)[0], 0.5f, 1.0f / 255.0f);
  EXPECT_NEAR(loaded.depth_m.at<float>(30, 30), 2.5f, 1e-3f);
  EXPECT_EQ(count_dynamic(loaded.weight), 100);
  EXPECT_EQ(history.bytes(), 4 * kW * kH * 6);
  std::vector<size_t> drawn;
  history.sample(3, drawn);
  EXPECT_EQ(std::set<size_t>(drawn.begin(), drawn.end()).size(), 3u);
  history.sample(10, drawn);
  EXPECT_EQ(drawn.size(), 4u);
  KeyframeHistory none(0, 1);
  none.offer(0, f, SE3::identity(), back);
  EXPECT_EQ(none.size(), 0u);
}

}  // namespace
}  // namespace splatmap
