// prepare_frame() at the shipped defaults (ProcessingConfig{}: 640x480 in, 320x240 out): depth is
// averaged per 2x2 block only on one surface and never blended across a depth edge, colour is
// the mean of each block, and a masked sample masks its block.

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/frame/processed_frame.hpp"

namespace splatmap {
namespace {

RgbdFrame edge_frame() {
  RgbdFrame f;
  f.camera = PinholeCamera{};  // 640x480
  f.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 100, 50));
  f.depth_m = cv::Mat(480, 640, CV_32F, cv::Scalar(1.0f));
  // A depth edge through the middle of the blocks of columns 100-101 (output column 50): left
  // samples at 1 m, right ones at 3 m. A slanted surface elsewhere: 1.000 / 1.004 m in a block.
  f.depth_m.colRange(101, 640).setTo(3.0f);
  f.depth_m.colRange(300, 302).setTo(3.0f);
  f.depth_m.col(301).setTo(3.012f);
  return f;
}

TEST(PrepareFrame, DepthIsNeverBlendedAcrossAnEdge) {
  ProcessedFrame out;
  prepare_frame(edge_frame(), ProcessingConfig{}, out);
  ASSERT_EQ(out.width(), 320);
  ASSERT_EQ(out.height(), 240);
  // The edge block holds 1 m and 3 m: the nearest surface, not their 2 m mean.
  EXPECT_FLOAT_EQ(out.depth_m.at<float>(120, 50), 1.0f);
  EXPECT_FLOAT_EQ(out.depth_m.at<float>(120, 49), 1.0f);
  EXPECT_FLOAT_EQ(out.depth_m.at<float>(120, 51), 3.0f);
  // One surface within 2 %: averaged.
  EXPECT_NEAR(out.depth_m.at<float>(120, 150), 3.006f, 1e-5f);
  EXPECT_NEAR(out.rgb.at<cv::Vec3f>(10, 10)[0], 200.0f / 255.0f, 1e-6f);
}

TEST(PrepareFrame, MaskedSampleMasksItsBlockAndInvalidDepthIsZero) {
  RgbdFrame f = edge_frame();
  f.mask = cv::Mat(480, 640, CV_8U, cv::Scalar(0));
  f.mask.at<uint8_t>(21, 41) = 255;
  f.depth_m.rowRange(200, 202).setTo(std::numeric_limits<float>::quiet_NaN());
  ProcessedFrame out;
  prepare_frame(f, ProcessingConfig{}, out);
  EXPECT_EQ(out.weight.at<float>(10, 20), 0.0f);
  EXPECT_EQ(out.weight.at<float>(10, 21), 1.0f);
  EXPECT_EQ(out.depth_m.at<float>(100, 20), 0.0f);
}

// A no-data sample (outside the sensor) marks its block; a frame without the mask gives none.
TEST(PrepareFrame, NoDataSampleMarksItsBlock) {
  RgbdFrame f = edge_frame();
  ProcessedFrame out;
  prepare_frame(f, ProcessingConfig{}, out);
  EXPECT_TRUE(out.no_data.empty());
  f.no_data = cv::Mat(480, 640, CV_8U, cv::Scalar(0));
  f.no_data.at<uint8_t>(21, 41) = 1;
  prepare_frame(f, ProcessingConfig{}, out);
  ASSERT_EQ(out.no_data.size(), cv::Size(320, 240));
  EXPECT_EQ(out.no_data.at<uint8_t>(10, 20), 255);
  EXPECT_EQ(cv::countNonZero(out.no_data), 1);
  EXPECT_EQ(out.weight.at<float>(10, 20), 1.0f);  // the pipeline zeroes it, after the prior
}

// Colour is the mean of each 2x2 block (cv::INTER_AREA's result, less its 8-bit rounding), and
// intensity is computed from it, on the frame being prepared (not a previous one in `out`).
TEST(PrepareFrame, ColourIsTheBlockMeanAndIntensityFollowsIt) {
  RgbdFrame f = edge_frame();
  cv::RNG rng(7);
  rng.fill(f.rgb, cv::RNG::UNIFORM, 0, 256);
  ProcessedFrame out;
  prepare_frame(edge_frame(), ProcessingConfig{}, out);  // out's buffers hold another frame
  prepare_frame(f, ProcessingConfig{}, out);
  cv::Mat area, area_f, gray;
  cv::resize(f.rgb, area, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  area.convertTo(area_f, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(out.rgb, gray, cv::COLOR_RGB2GRAY);
  EXPECT_LE(cv::norm(out.rgb, area_f, cv::NORM_INF), 0.5 / 255.0 + 1e-6);
  EXPECT_LE(cv::norm(out.gray, gray, cv::NORM_INF), 1e-6);
  const cv::Vec3b* p = f.rgb.ptr<cv::Vec3b>(20) + 30;
  const cv::Vec3b* q = f.rgb.ptr<cv::Vec3b>(21) + 30;
  EXPECT_NEAR(out.rgb.at<cv::Vec3f>(10, 15)[1],
              (p[0][1] + p[1][1] + q[0][1] + q[1][1]) / (4 * 255.0f), 1e-6f);
}

}  // namespace
}  // namespace splatmap
