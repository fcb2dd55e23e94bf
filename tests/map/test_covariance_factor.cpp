// factor_covariance(): Sigma -> (log scale, quaternion) -> Sigma round trips, including
// degenerate (flat, needle, zero) and near-isotropic covariances.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/map/covariance_factor.hpp"

namespace splatmap {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

void expect_round_trip(const Eigen::Matrix3d& sigma, double tol) {
  const ScaleRotation f = factor_covariance(sigma);
  EXPECT_NEAR(f.quat.norm(), 1.0f, 1e-6f);
  const Eigen::Matrix3d back = covariance_of(f.log_scale, f.quat);
  EXPECT_LE((back - sigma).norm(), tol * std::max(sigma.norm(), 1e-12)) << "sigma\n"
                                                                        << sigma << "\nback\n"
                                                                        << back;
}

TEST(CovarianceFactor, RoundTripsRandomAnisotropicCovariances) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> log_s(std::log(1e-4), std::log(0.3));
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R = random_rotation(rng);
    const Eigen::Vector3d s(std::exp(log_s(rng)), std::exp(log_s(rng)), std::exp(log_s(rng)));
    expect_round_trip(R * s.array().square().matrix().asDiagonal() * R.transpose(), 1e-5);
  }
}

TEST(CovarianceFactor, DegenerateAndNearIsotropicCases) {
  std::mt19937 rng(5);
  const Eigen::Matrix3d R = random_rotation(rng);
  auto with = [&](double a, double b, double c) {
    return Eigen::Matrix3d(R * Eigen::Vector3d(a * a, b * b, c * c).asDiagonal() * R.transpose());
  };
  expect_round_trip(with(0.01, 0.01, 0.01), 1e-5);               // isotropic
  expect_round_trip(with(0.01, 0.01 * (1 + 1e-7), 0.01), 1e-5);  // near-isotropic
  expect_round_trip(with(0.02, 0.02, 1e-4), 1e-5);               // flat surfel
  expect_round_trip(with(0.05, 1e-4, 1e-4), 1e-5);               // needle
  // Rank deficient: the zero axis is clamped to kMinCovarianceStdM, all finite.
  const ScaleRotation flat = factor_covariance(with(0.02, 0.02, 0.0));
  EXPECT_TRUE(flat.log_scale.allFinite());
  EXPECT_NEAR(flat.log_scale.minCoeff(), std::log(kMinCovarianceStdM), 1e-3);
  expect_round_trip(with(0.02, 0.02, 0.0), 1e-6);
  const ScaleRotation zero = factor_covariance(Eigen::Matrix3d::Zero());
  EXPECT_TRUE(zero.log_scale.allFinite() && zero.quat.allFinite());
}

TEST(CovarianceFactor, RotationIsProperAndAxesMatchScales) {
  const Eigen::Matrix3d sigma = Eigen::Vector3d(4e-4, 1e-4, 9e-4).asDiagonal();
  const ScaleRotation f = factor_covariance(sigma);
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(f.quat[0], f.quat[1], f.quat[2], f.quat[3]).toRotationMatrix();
  EXPECT_NEAR(R.determinant(), 1.0, 1e-6);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = R.col(k);
    EXPECT_NEAR(axis.dot(sigma * axis), std::exp(2.0 * f.log_scale[k]), 1e-9);
  }
}

}  // namespace
}  // namespace splatmap
