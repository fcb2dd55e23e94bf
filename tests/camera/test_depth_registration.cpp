// Depth-to-colour registration: identity reproduces the input; against the synthetic room, depth
// warped from a depth camera into a colour camera 2.5 cm away matches depth rendered there.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/frame/rgbd_frame.hpp"
#include "core/geometry/se3.hpp"
#include "drivers/camera/depth_registration.hpp"
#include "drivers/synthetic/synthetic_source.hpp"

namespace splatmap::camera {
namespace {

TEST(DepthRegistration, IdentityReproducesTheInputExactly) {
  PinholeCamera camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = camera.fy = 60.0;
  camera.cx = 31.5;
  camera.cy = 23.5;
  cv::Mat depth(48, 64, CV_32FC1);
  cv::randu(depth, 0.3, 6.0);
  depth(cv::Rect(10, 10, 8, 5)).setTo(0.0f);
  cv::Mat out;
  register_depth_to_color(depth, camera, camera, SE3::identity(), out);
  ASSERT_EQ(out.type(), CV_32FC1);
  ASSERT_EQ(out.size(), depth.size());
  EXPECT_EQ(cv::countNonZero(out != depth), 0);
}

TEST(DepthRegistration, ZBufferKeepsTheNearestAndOutsideStaysZero) {
  PinholeCamera camera;
  camera.width = 8;
  camera.height = 8;
  camera.fx = camera.fy = 8.0;
  camera.cx = camera.cy = 3.5;
  cv::Mat depth(8, 8, CV_32FC1, cv::Scalar(0.0f));
  depth.at<float>(3, 3) = 2.0f;
  depth.at<float>(3, 4) = 1.0f;
  // Colour camera 0.125 m to the right: a point moves 1/z px left, so (4,3) at 1 m lands on
  // u = 3 and (3,3) at 2 m on u = 2.5, rounded to 3: both hit (3,3) and the nearer one wins.
  const SE3 T_c_d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.125, 0, 0));
  cv::Mat out;
  register_depth_to_color(depth, camera, camera, T_c_d, out);
  EXPECT_EQ(out.at<float>(3, 3), 1.0f);
  EXPECT_EQ(cv::countNonZero(out), 1);
  // A point moved out of the image leaves nothing behind.
  depth.setTo(0.0f);
  depth.at<float>(3, 0) = 1.0f;
  register_depth_to_color(depth, camera, camera, T_c_d, out);
  EXPECT_EQ(cv::countNonZero(out), 0);
}

/// Pixels of `depth` at least `margin` from the border whose 7x7 neighbourhood has no depth jump
/// (occlusion edge) over 2 %.
cv::Mat smooth_interior(const cv::Mat& depth, int margin) {
  cv::Mat hi, lo;
  const cv::Mat kernel = cv::Mat::ones(7, 7, CV_8U);
  cv::dilate(depth, hi, kernel);
  cv::erode(depth, lo, kernel);
  cv::Mat mask = ((hi - lo) < 0.02 * depth) & (depth > 0) & (lo > 0);
  cv::Mat inner = cv::Mat::zeros(depth.size(), CV_8U);
  inner(cv::Rect(margin, margin, depth.cols - 2 * margin, depth.rows - 2 * margin)).setTo(255);
  return mask & inner;
}

/// Renders depth at a depth camera, registers it into a colour camera 2.5 cm to the side and
/// slightly rotated, and compares with depth rendered at the colour camera away from borders and
/// occlusion edges: coverage > 90 %, median and 90th percentile |error| < 1 mm.
void expect_matches_rendered_depth(const PinholeCamera& depth_camera,
                                   const PinholeCamera& color_camera) {
  SyntheticConfig depth_config, color_config;
  depth_config.camera = depth_camera;
  color_config.camera = color_camera;
  const SyntheticSource depth_source(depth_config), color_source(color_config);
  const SE3 T_w_d = SyntheticSource::pose_at(2.0);
  const SE3 T_d_c(so3_exp(Eigen::Vector3d(0.01, -0.02, 0.005)), Eigen::Vector3d(0.025, 0, 0));
  RgbdFrame at_depth, at_color;
  depth_source.render(T_w_d, 2.0, at_depth);
  color_source.render(T_w_d * T_d_c, 2.0, at_color);
  cv::Mat registered;
  register_depth_to_color(at_depth.depth_m, depth_camera, color_camera, T_d_c.inverse(),
                          registered);

  const cv::Mat region = smooth_interior(at_color.depth_m, 20);
  std::vector<double> errors;
  int total = 0;
  for (int v = 0; v < region.rows; ++v) {
    for (int u = 0; u < region.cols; ++u) {
      if (!region.at<uint8_t>(v, u)) continue;
      ++total;
      const float z = registered.at<float>(v, u);
      if (z > 0) errors.push_back(std::abs(z - at_color.depth_m.at<float>(v, u)));
    }
  }
  ASSERT_GT(total, region.rows * region.cols / 2);
  ASSERT_FALSE(errors.empty());
  const double coverage = static_cast<double>(errors.size()) / total;
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  const double median_m = errors[errors.size() / 2];
  std::nth_element(errors.begin(), errors.begin() + errors.size() * 9 / 10, errors.end());
  const double p90_m = errors[errors.size() * 9 / 10];
  std::printf("registration: coverage %.4f, |error| median %.3g m, p90 %.3g m over %d pixels\n",
              coverage, median_m, p90_m, total);
  EXPECT_GT(coverage, 0.90);
  EXPECT_LT(median_m, 0.001);
  EXPECT_LT(p90_m, 0.001);
}

TEST(DepthRegistration, MatchesDepthRenderedAtTheColourCamera) {
  expect_matches_rendered_depth(PinholeCamera{}, PinholeCamera{});
}

TEST(DepthRegistration, MatchesWithOtherColourIntrinsicsAndSize) {
  PinholeCamera color_camera;
  color_camera.width = 600;
  color_camera.height = 450;
  color_camera.fx = 510.0;
  color_camera.fy = 512.0;
  color_camera.cx = 302.0;
  color_camera.cy = 221.5;
  expect_matches_rendered_depth(PinholeCamera{}, color_camera);
}

}  // namespace
}  // namespace splatmap::camera
