#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/frame/rgbd_frame.hpp"
#include "core/geometry/camera.hpp"

namespace splatmap {
namespace {

TEST(PinholeCamera, ProjectBackprojectRoundTrip) {
  PinholeCamera cam;
  const Eigen::Vector3d p = cam.backproject(100.25, 400.5, 2.0);
  const Eigen::Vector2d uv = cam.project(p);
  EXPECT_NEAR(uv.x(), 100.25, 1e-12);
  EXPECT_NEAR(uv.y(), 400.5, 1e-12);
  EXPECT_DOUBLE_EQ(p.z(), 2.0);
}

TEST(PinholeCamera, PyramidLevelsKeepRaysConsistent) {
  PinholeCamera cam{517.3, 516.5, 318.6, 255.3, 640, 480, {}};
  const PinholeCamera half = cam.scaled(1);
  EXPECT_EQ(half.width, 320);
  EXPECT_EQ(half.height, 240);
  EXPECT_DOUBLE_EQ(half.fx, cam.fx / 2);
  // The centre of level-1 pixel (u, v) is the centre of the 2x2 block (2u + 0.5, 2v + 0.5).
  const Eigen::Vector3d ray1 = half.backproject(10, 20, 1.0);
  const Eigen::Vector3d ray0 = cam.backproject(2 * 10 + 0.5, 2 * 20 + 0.5, 1.0);
  EXPECT_LT((ray0 - ray1).norm(), 1e-12);
  EXPECT_EQ(cam.scaled(3).width, 80);
}

TEST(PinholeCamera, ValidateNamesTheField) {
  PinholeCamera cam;
  EXPECT_FALSE(cam.validate().has_value());
  cam.fx = -1;
  ASSERT_TRUE(cam.validate().has_value());
  EXPECT_NE(cam.validate()->detail.find("camera.fx"), std::string::npos);
  cam = PinholeCamera{};
  cam.width = 0;
  EXPECT_NE(cam.validate()->detail.find("camera.width"), std::string::npos);
}

TEST(Undistorter, RestoresStraightLinesOfADistortedImage) {
  // Render an ideal image of a point grid, distort it with the forward model, undistort, compare
  // dot positions with the ideal ones.
  PinholeCamera cam{
      517.3, 516.5, 318.6, 255.3, 640, 480, {0.2624, -0.9531, -0.0054, 0.0026, 1.1633}};
  PinholeCamera ideal = cam;
  ideal.distortion = {};
  cv::Mat ideal_img(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 40; v < 480; v += 80)
    for (int u = 40; u < 640; u += 80)
      cv::circle(ideal_img, {u, v}, 3, cv::Scalar(255, 255, 255), -1);
  // Distorted image: for each distorted pixel find the ideal pixel by iterating the inverse model.
  cv::Mat map_x(480, 640, CV_32F), map_y(480, 640, CV_32F);
  const auto [k1, k2, p1, p2, k3] = cam.distortion;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const double xd = (u - cam.cx) / cam.fx, yd = (v - cam.cy) / cam.fy;
      double x = xd, y = yd;
      for (int it = 0; it < 30; ++it) {
        const double r2 = x * x + y * y;
        const double rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
        const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
        const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
        x = (xd - dx) / rad;
        y = (yd - dy) / rad;
      }
      map_x.at<float>(v, u) = static_cast<float>(cam.fx * x + cam.cx);
      map_y.at<float>(v, u) = static_cast<float>(cam.fy * y + cam.cy);
    }
  cv::Mat distorted, restored;
  cv::remap(ideal_img, distorted, map_x, map_y, cv::INTER_LINEAR);
  Undistorter und(cam);
  EXPECT_FALSE(und.output_camera().has_distortion());
  und.undistort_color(distorted, restored);
  // Compare the central region (corners lose content to the crop); mean abs difference small.
  const cv::Rect roi(120, 100, 400, 280);
  cv::Mat diff;
  cv::absdiff(restored(roi), ideal_img(roi), diff);
  EXPECT_LT(cv::mean(diff)[0], 3.0);
  cv::Mat raw_diff;
  cv::absdiff(distorted(roi), ideal_img(roi), raw_diff);
  EXPECT_GT(cv::mean(raw_diff)[0], 2 * cv::mean(diff)[0]);  // the test image really is distorted

  // Depth uses nearest neighbour: no blended values appear.
  cv::Mat depth(480, 640, CV_32F, cv::Scalar(1.0f)), depth_out;
  depth(cv::Rect(0, 0, 320, 480)).setTo(3.0f);
  und.undistort_depth(depth, depth_out);
  for (int v = 0; v < 480; v += 7)
    for (int u = 0; u < 640; u += 7) {
      const float d = depth_out.at<float>(v, u);
      EXPECT_TRUE(d == 0.0f || d == 1.0f || d == 3.0f) << d;
    }
}

// The no-data mask is exactly where the undistorted colour is not the sensor's: a white
// image stays white at every sensed pixel, and every pixel that darkens (black fill or a blend
// with it) is marked. TUM fr1's distortion leaves a border at the corners and edges.
TEST(Undistorter, NoDataMarksExactlyThePixelsOutsideTheSensor) {
  const PinholeCamera cam{
      517.3, 516.5, 318.6, 255.3, 640, 480, {0.2624, -0.9531, -0.0054, 0.0026, 1.1633}};
  const Undistorter und(cam);
  const cv::Mat& no_data = und.no_data();
  ASSERT_EQ(no_data.type(), CV_8UC1);
  ASSERT_EQ(no_data.size(), cv::Size(640, 480));
  const cv::Mat white(480, 640, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat out;
  und.undistort_color(white, out);
  int marked = 0, darkened = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const bool dark = out.at<cv::Vec3b>(v, u) != cv::Vec3b(255, 255, 255);
      const bool none = no_data.at<uint8_t>(v, u) != 0;
      marked += none;
      darkened += dark;
      if (dark) {
        EXPECT_TRUE(none) << u << "," << v;
      }
    }
  }
  EXPECT_EQ(no_data.at<uint8_t>(0, 0), 255);      // a corner
  EXPECT_EQ(no_data.at<uint8_t>(240, 320), 0);    // the centre
  EXPECT_GT(darkened, 640 * 480 / 50);            // the border is real (several %)
  EXPECT_LT(marked, darkened + 640 * 480 / 100);  // marked ~= darkened (a few exactly-white)
}

TEST(RgbdFrame, ValidateChecksTypesAndSizes) {
  RgbdFrame f;
  f.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(0));
  f.depth_m = cv::Mat(480, 640, CV_32F, cv::Scalar(1.0f));
  EXPECT_FALSE(validate_frame(f).has_value());
  f.depth_m = cv::Mat(240, 320, CV_32F);
  EXPECT_EQ(validate_frame(f)->code, ErrorCode::kWrongSize);
  f.depth_m = cv::Mat(480, 640, CV_8U);
  EXPECT_EQ(validate_frame(f)->code, ErrorCode::kBadDepthFormat);
  f.depth_m = cv::Mat(480, 640, CV_32F, cv::Scalar(1.0f));
  f.no_data = cv::Mat(240, 320, CV_8U, cv::Scalar(0));
  EXPECT_EQ(validate_frame(f)->code, ErrorCode::kWrongSize);
}

}  // namespace
}  // namespace splatmap
