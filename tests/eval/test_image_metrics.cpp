#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "core/eval/image_metrics.hpp"

namespace splatmap {
namespace {

constexpr int kW = 48;
constexpr int kH = 40;

cv::Mat random_image(uint64_t seed) {
  cv::Mat img(kH, kW, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 20, 201);  // room for +-50 without saturation
  return img;
}

cv::Mat noisy(const cv::Mat& img, double sigma, uint64_t seed) {
  cv::Mat noise(img.size(), CV_64FC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat as_double, out;
  img.convertTo(as_double, CV_64FC3);
  cv::Mat(as_double + noise).convertTo(out, CV_8UC3);
  return out;
}

// Reflect-101 border index, as OpenCV's default.
int reflect101(int i, int n) { return i < 0 ? -i : (i >= n ? 2 * n - 2 - i : i); }

// Slow reference SSIM of one pixel, straight from Wang et al. 2004 Eq. 13 with an 11x11 Gaussian
// window (sigma 1.5), averaged over the three channels.
double reference_ssim_at(const cv::Mat& a, const cv::Mat& b, int row, int col) {
  const int r = 5;
  const double sigma = 1.5, c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double w_sum = 0.0;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) w_sum += std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
  double total = 0.0;
  for (int ch = 0; ch < 3; ++ch) {
    double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma)) / w_sum;
        const int y = reflect101(row + dy, a.rows), x = reflect101(col + dx, a.cols);
        const double u = a.at<cv::Vec3b>(y, x)[ch] / 255.0, v = b.at<cv::Vec3b>(y, x)[ch] / 255.0;
        mx += w * u;
        my += w * v;
        sxx += w * u * u;
        syy += w * v * v;
        sxy += w * u * v;
      }
    }
    sxx -= mx * mx;
    syy -= my * my;
    sxy -= mx * my;
    total += (2 * mx * my + c1) * (2 * sxy + c2) / ((mx * mx + my * my + c1) * (sxx + syy + c2));
  }
  return total / 3.0;
}

cv::Mat single_pixel_mask(int row, int col) {
  cv::Mat mask(kH, kW, CV_8UC1, cv::Scalar(0));
  mask.at<uint8_t>(row, col) = 255;
  return mask;
}

TEST(Psnr, IdenticalImagesGiveInfinity) {
  const cv::Mat a = random_image(1);
  auto psnr = compute_psnr(a, a.clone());
  ASSERT_TRUE(psnr) << psnr.error().to_string();
  EXPECT_EQ(*psnr, std::numeric_limits<double>::infinity());
}

TEST(Psnr, ConstantOffsetMatchesTheFormula) {
  const cv::Mat a = random_image(2);
  const cv::Mat b = a + cv::Scalar::all(10);
  auto psnr = compute_psnr(a, b);
  ASSERT_TRUE(psnr);
  EXPECT_NEAR(*psnr, 10.0 * std::log10(1.0 / std::pow(10.0 / 255.0, 2)), 1e-9);  // 28.13 dB
}

TEST(Psnr, MaskSelectsThePixelsCompared) {
  const cv::Mat a = random_image(3);
  cv::Mat b = a.clone();
  b(cv::Rect(0, 0, kW / 2, kH)) += cv::Scalar::all(50);  // left half differs by 50
  cv::Mat right(kH, kW, CV_8UC1, cv::Scalar(0));
  right(cv::Rect(kW / 2, 0, kW / 2, kH)).setTo(255);
  EXPECT_EQ(*compute_psnr(a, b, right), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(*compute_psnr(a, b, ~right), 20.0 * std::log10(255.0 / 50.0), 1e-9);
  EXPECT_NEAR(*compute_psnr(a, b), 20.0 * std::log10(255.0 / 50.0) + 10.0 * std::log10(2.0), 1e-9);
}

TEST(Ssim, IdenticalImagesGiveOne) {
  const cv::Mat a = random_image(4);
  EXPECT_NEAR(*compute_ssim(a, a.clone()), 1.0, 1e-12);
}

TEST(Ssim, DecreasesWithNoise) {
  const cv::Mat a = random_image(5);
  const double weak = *compute_ssim(a, noisy(a, 5.0, 6));
  const double strong = *compute_ssim(a, noisy(a, 25.0, 7));
  EXPECT_LT(weak, 0.999);
  EXPECT_LT(strong, weak);
  EXPECT_GT(strong, 0.0);
}

TEST(Ssim, MatchesTheSlowReferenceInsideAndAtTheBorder) {
  const cv::Mat a = random_image(8);
  const cv::Mat b = noisy(a, 15.0, 9);
  for (auto [row, col] : {std::pair{20, 17}, {0, 0}, {kH - 1, 3}, {2, kW - 2}}) {
    auto ssim = compute_ssim(a, b, single_pixel_mask(row, col));
    ASSERT_TRUE(ssim);
    EXPECT_NEAR(*ssim, reference_ssim_at(a, b, row, col), 1e-9) << row << "," << col;
  }
}

TEST(Ssim, MaskIgnoresPixelsOutsideIt) {
  const cv::Mat a = random_image(10);
  cv::Mat b = a.clone();
  cv::Mat left = b(cv::Rect(0, 0, 16, kH));
  noisy(left, 20.0, 11).copyTo(left);
  // Mask starts 16 columns right of the damage, beyond the 11x11 window's reach.
  cv::Mat far(kH, kW, CV_8UC1, cv::Scalar(0));
  far(cv::Rect(32, 0, kW - 32, kH)).setTo(255);
  EXPECT_NEAR(*compute_ssim(a, b, far), 1.0, 1e-12);
  EXPECT_LT(*compute_ssim(a, b), 0.99);
}

TEST(ImageMetrics, RejectsMismatchedInputs) {
  const cv::Mat a = random_image(12);
  const cv::Mat small(kH / 2, kW, CV_8UC3, cv::Scalar::all(0));
  auto size = compute_psnr(a, small);
  ASSERT_FALSE(size);
  EXPECT_EQ(size.error().code, ErrorCode::kWrongSize);
  const cv::Mat gray(kH, kW, CV_8UC1, cv::Scalar(0));
  EXPECT_FALSE(compute_ssim(gray, gray));
  const cv::Mat empty_mask(kH, kW, CV_8UC1, cv::Scalar(0));
  EXPECT_FALSE(compute_psnr(a, a, empty_mask));
  EXPECT_FALSE(compute_ssim(a, a, cv::Mat(kH, kW + 1, CV_8UC1, cv::Scalar(255))));
}

TEST(ImageMetrics, ValidDepthMaskKeepsFinitePositiveDepth) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const cv::Mat depth_m = (cv::Mat_<float>(1, 5) << 0.0f, nan, inf, -1.0f, 1.5f);
  const cv::Mat mask = valid_depth_mask(depth_m);
  ASSERT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask), 1);
  EXPECT_EQ(mask.at<uint8_t>(0, 4), 255);
}

}  // namespace
}  // namespace splatmap
