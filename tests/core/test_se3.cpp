#include <gtest/gtest.h>

#include <random>

#include "core/geometry/se3.hpp"

namespace splatmap {
namespace {

Vector6d random_xi(std::mt19937& rng, double rot_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 3; ++i) xi[i] = n(rng);
  for (int i = 3; i < 6; ++i) xi[i] = rot_scale * n(rng);
  return xi;
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937 rng(1);
  for (double rot_scale : {1e-9, 1e-6, 1e-3, 0.5, 1.5}) {
    for (int i = 0; i < 50; ++i) {
      Vector6d xi = random_xi(rng, rot_scale);
      if (xi.tail<3>().norm() > 3.0) continue;  // log returns angles in [0, pi]
      const Vector6d back = SE3::exp(xi).log();
      EXPECT_LT((back - xi).norm(), 1e-9 * std::max(1.0, xi.norm())) << "rot_scale " << rot_scale;
    }
  }
}

TEST(SE3, ExpMatchesMatrixExponential) {
  // exp(xi) must equal the 4x4 matrix exponential of the twist [phi^ rho; 0 0] (series sum).
  std::mt19937 rng(2);
  for (int i = 0; i < 20; ++i) {
    const Vector6d xi = random_xi(rng, 0.7);
    Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
    X.topLeftCorner<3, 3>() = hat(xi.tail<3>());
    X.topRightCorner<3, 1>() = xi.head<3>();
    Eigen::Matrix4d sum = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * X / k;
      sum += term;
    }
    EXPECT_LT((SE3::exp(xi).matrix() - sum).norm(), 1e-10);
  }
}

TEST(SE3, CompositionInverseAndAction) {
  std::mt19937 rng(3);
  const SE3 T_a_b = SE3::exp(random_xi(rng, 1.0));
  const SE3 T_b_c = SE3::exp(random_xi(rng, 1.0));
  const Eigen::Vector3d p_c(0.3, -1.2, 2.5);
  EXPECT_LT(((T_a_b * T_b_c) * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-12);
  EXPECT_LT(((T_a_b * T_b_c).matrix() - T_a_b.matrix() * T_b_c.matrix()).norm(), 1e-12);
  EXPECT_LT((T_a_b * T_a_b.inverse()).log().norm(), 1e-12);
  EXPECT_LT((T_a_b.inverse().matrix() - T_a_b.matrix().inverse()).norm(), 1e-12);
}

TEST(SE3, AngleNearPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const SE3 T(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI - 1e-7, axis)), Eigen::Vector3d::Zero());
  EXPECT_NEAR(T.angle(), M_PI - 1e-7, 1e-9);
  EXPECT_NEAR((T.log().tail<3>() - (M_PI - 1e-7) * axis).norm(), 0.0, 1e-6);
}

TEST(SE3, InterpolateEndpointsAndMidpoint) {
  std::mt19937 rng(4);
  const SE3 a = SE3::exp(random_xi(rng, 1.0));
  const Vector6d d = random_xi(rng, 0.4);
  const SE3 b = a * SE3::exp(d);
  EXPECT_LT((interpolate(a, b, 0.0).inverse() * a).log().norm(), 1e-12);
  EXPECT_LT((interpolate(a, b, 1.0).inverse() * b).log().norm(), 1e-10);
  const SE3 mid = interpolate(a, b, 0.5);
  EXPECT_LT(((a * SE3::exp(0.5 * d)).inverse() * mid).log().norm(), 1e-10);
}

}  // namespace
}  // namespace splatmap
