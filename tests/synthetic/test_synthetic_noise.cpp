// The Kinect-like sensor model: axial noise level, holes, colour noise, determinism.
#include <gtest/gtest.h>

#include "drivers/synthetic/sensor_noise.hpp"
#include "synthetic_test_util.hpp"

namespace splatmap {
namespace {

struct NoisyAndClean {
  std::vector<RgbdFrame> noisy, clean;
};

NoisyAndClean read_pair(SyntheticConfig config, int n) {
  config.num_frames = n;
  config.depth_noise = false;
  SyntheticSource clean(config);
  config.depth_noise = true;
  SyntheticSource noisy(config);
  return {test::read_frames(noisy, n), test::read_frames(clean, n)};
}

TEST(SyntheticNoise, AxialSigmaFollowsNguyen2012) {
  EXPECT_NEAR(synthetic::kinect_axial_sigma_m(0.4), 0.0012, 1e-12);
  EXPECT_NEAR(synthetic::kinect_axial_sigma_m(2.4), 0.0012 + 0.0019 * 4.0, 1e-12);
}

TEST(SyntheticNoise, DepthErrorHasTheModelledSigmaAndHoles) {
  const NoisyAndClean p = read_pair(SyntheticConfig{}, 3);
  for (size_t i = 0; i < p.noisy.size(); ++i) {
    const cv::Mat& noisy = p.noisy[i].depth_m;
    const cv::Mat& clean = p.clean[i].depth_m;
    double sum = 0, sum2 = 0;
    int valid = 0, holes = 0;
    for (int v = 0; v < noisy.rows; ++v) {
      for (int u = 0; u < noisy.cols; ++u) {
        const float z = noisy.at<float>(v, u), z0 = clean.at<float>(v, u);
        if (z == 0.0f) {
          ++holes;
          continue;
        }
        const double r = (z - z0) / synthetic::kinect_axial_sigma_m(z0);
        sum += r, sum2 += r * r, ++valid;
      }
    }
    const double mean = sum / valid, sd = std::sqrt(sum2 / valid - mean * mean);
    EXPECT_NEAR(mean, 0.0, 0.05) << i;
    EXPECT_NEAR(sd, 1.0, 0.1) << i;
    const double hole_fraction = holes / static_cast<double>(noisy.total());
    EXPECT_GT(hole_fraction, 0.003) << i;
    EXPECT_LT(hole_fraction, 0.2) << i;
  }
}

TEST(SyntheticNoise, HolesAtDiscontinuitiesGrazingAnglesAndRange) {
  SyntheticConfig config;
  config.max_range_m = 3.0;
  config.dropout_blobs = 0;
  const NoisyAndClean p = read_pair(config, 1);
  const cv::Mat& noisy = p.noisy[0].depth_m;
  const cv::Mat& clean = p.clean[0].depth_m;
  int jumps = 0, far = 0;
  for (int v = 1; v + 1 < clean.rows; ++v) {
    for (int u = 1; u + 1 < clean.cols; ++u) {
      const float z0 = clean.at<float>(v, u);
      if (z0 > 3.0f) {
        ++far;
        EXPECT_EQ(noisy.at<float>(v, u), 0.0f) << "beyond max range at " << u << "," << v;
      }
      if (std::abs(clean.at<float>(v, u + 1) - z0) > 0.1f * z0) {
        ++jumps;
        EXPECT_EQ(noisy.at<float>(v, u), 0.0f) << "depth edge at " << u << "," << v;
      }
    }
  }
  EXPECT_GT(far, 1000);
  EXPECT_GT(jumps, 100);
}

TEST(SyntheticNoise, DisparityQuantisationSnapsToSteps) {
  SyntheticConfig config;
  config.quantize_disparity = true;
  const NoisyAndClean p = read_pair(config, 1);
  const double fb = config.camera.fx * config.disparity_baseline_m;
  const cv::Mat& d = p.noisy[0].depth_m;
  for (int v = 0; v < d.rows; v += 7) {
    for (int u = 0; u < d.cols; u += 7) {
      const float z = d.at<float>(v, u);
      if (z == 0.0f) continue;
      const double steps = fb / z / config.disparity_step_px;
      EXPECT_NEAR(steps, std::round(steps), 1e-3) << u << "," << v;
    }
  }
}

TEST(SyntheticNoise, ColourNoiseIsMild) {
  const NoisyAndClean p = read_pair(SyntheticConfig{}, 1);
  cv::Mat diff;
  cv::absdiff(p.noisy[0].rgb, p.clean[0].rgb, diff);
  const double mean_abs = cv::mean(diff.reshape(1))[0];
  EXPECT_GT(mean_abs, 0.5);  // sigma 1.5 levels: E|e| ~ 1.2
  EXPECT_LT(mean_abs, 2.5);
}

TEST(SyntheticNoise, IsDeterministicPerSeedAndFrame) {
  SyntheticConfig config;
  config.depth_noise = true;
  config.num_frames = 2;
  SyntheticSource a(config), b(config);
  config.seed = 7;
  SyntheticSource c(config);
  const auto fa = test::read_frames(a, 2), fb = test::read_frames(b, 2),
             fc = test::read_frames(c, 2);
  for (size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(cv::countNonZero(fa[i].depth_m != fb[i].depth_m), 0) << i;
    EXPECT_GT(cv::countNonZero(fa[i].depth_m != fc[i].depth_m), 100000) << i;
  }
}

}  // namespace
}  // namespace splatmap
