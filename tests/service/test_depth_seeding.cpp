#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "core/mapping/depth_seeding.hpp"

namespace splatmap {
namespace {

RgbdFrame flat_frame(float depth_m) {
  RgbdFrame f;
  f.camera = PinholeCamera{};
  f.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(255, 128, 0));
  f.depth_m = cv::Mat(480, 640, CV_32F, cv::Scalar(depth_m));
  return f;
}

TEST(DepthSeeding, PlacesGaussiansOnTheBackProjectedSurface) {
  RgbdFrame f = flat_frame(2.0f);
  f.depth_m.at<float>(4, 4) = 0.0f;  // first grid pixel invalid
  const SE3 T_w_c(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())),
                  Eigen::Vector3d(1, 2, 3));
  GaussianMap map;
  DepthSeedingConfig cfg;
  const int64_t added = seed_gaussians_from_depth(f, T_w_c, cfg, 7, map);
  EXPECT_EQ(added, 80 * 60 - 1);
  ASSERT_EQ(map.size(), static_cast<size_t>(added));
  EXPECT_FALSE(map.validate().has_value());
  for (size_t i = 0; i < map.size(); i += 97) {
    const GaussianParams g = map.get(i);
    const Eigen::Vector3d p_c = T_w_c.inverse() * g.mean.cast<double>();
    EXPECT_NEAR(p_c.z(), 2.0, 1e-5);
    // A fronto-parallel surfel: in-plane std-dev = scale_factor * grid spacing on the surface =
    // 0.5 * 8 * 2 / 525, thickness_ratio of that along the camera's optical axis.
    Eigen::Vector3f s = g.log_scale.array().exp();
    std::sort(s.data(), s.data() + 3);
    EXPECT_NEAR(s[2], 0.5 * 8 * 2.0 / 525.0, 1e-6);
    EXPECT_NEAR(s[1], 0.5 * 8 * 2.0 / 525.0, 1e-6);
    EXPECT_NEAR(s[0], cfg.thickness_ratio * 0.5 * 8 * 2.0 / 525.0, 1e-6);
    EXPECT_NEAR(sh_dc_to_rgb(g.sh_dc.x()), 1.0, 1e-6);
    EXPECT_NEAR(sh_dc_to_rgb(g.sh_dc.y()), 128 / 255.0, 1e-6);
    EXPECT_NEAR(sigmoid(g.opacity_logit), cfg.initial_opacity, 1e-6);
    EXPECT_EQ(map.stats().created_frame[i], 7);
  }
}

// On a slanted plane (depth grows 0.5 mm per pixel to the right) every surfel projects to an
// isotropic image footprint of scale_factor * stride pixels: seeds tile the image whatever the
// slant.
TEST(DepthSeeding, SurfelsOnASlantedPlaneProjectToTheGridFootprint) {
  RgbdFrame f = flat_frame(2.0f);
  for (int v = 0; v < f.height(); ++v) {
    for (int u = 0; u < f.width(); ++u) f.depth_m.at<float>(v, u) = 1.5f + 5e-4f * u;
  }
  GaussianMap map;
  DepthSeedingConfig cfg;
  ASSERT_GT(seed_gaussians_from_depth(f, SE3(), cfg, 0, map), 1000);
  const PinholeCamera& cam = f.camera;
  const double sigma_px = cfg.scale_factor * cfg.pixel_stride;
  for (size_t i = 0; i < map.size(); i += 131) {
    const GaussianParams g = map.get(i);
    const Eigen::Vector3d p = g.mean.cast<double>();
    const Eigen::Quaterniond q(g.quat[0], g.quat[1], g.quat[2], g.quat[3]);
    const Eigen::Vector3d sc = g.log_scale.cast<double>().array().exp();
    const Eigen::Matrix3d M = q.toRotationMatrix() * sc.asDiagonal();
    Eigen::Matrix<double, 2, 3> J;
    J << cam.fx / p.z(), 0, -cam.fx * p.x() / (p.z() * p.z()), 0, cam.fy / p.z(),
        -cam.fy * p.y() / (p.z() * p.z());
    const Eigen::Matrix2d cov2d = J * M * M.transpose() * J.transpose();
    // Up to the thin axis' own projection (thickness_ratio^2 of it at most).
    EXPECT_NEAR(cov2d(0, 0), sigma_px * sigma_px, 0.02 * sigma_px * sigma_px) << i;
    EXPECT_NEAR(cov2d(1, 1), sigma_px * sigma_px, 0.02 * sigma_px * sigma_px) << i;
    EXPECT_NEAR(cov2d(0, 1), 0.0, 0.02 * sigma_px * sigma_px) << i;
  }
}

TEST(DepthSeedingConfig, LeavesOutMaskedAndOutOfRangePixels) {
  RgbdFrame f = flat_frame(2.0f);
  f.mask = cv::Mat(480, 640, CV_8U, cv::Scalar(0));
  f.mask(cv::Rect(0, 0, 320, 480)).setTo(255);  // left half dynamic
  GaussianMap map;
  DepthSeedingConfig cfg;
  EXPECT_EQ(seed_gaussians_from_depth(f, SE3(), cfg, 0, map), 40 * 60);
  cfg.max_depth_m = 1.5;
  EXPECT_EQ(seed_gaussians_from_depth(f, SE3(), cfg, 0, map), 0);
  f.depth_m.setTo(std::numeric_limits<float>::quiet_NaN());
  cfg = DepthSeedingConfig{};
  EXPECT_EQ(seed_gaussians_from_depth(f, SE3(), cfg, 0, map), 0);
  cfg.pixel_stride = 0;
  EXPECT_NE(cfg.validate()->detail.find("seeding.pixel_stride"), std::string::npos);
}

}  // namespace
}  // namespace splatmap
