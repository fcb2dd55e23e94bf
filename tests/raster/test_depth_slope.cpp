// The per-pixel depth slope (projection.hpp, depth_slope) against its definition, and its VJP
// against central finite differences in double (mean, covariance factor and pose), including the
// clamp at grazing planes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/raster/projection.hpp"

namespace splatmap::raster {
namespace {

ViewParams test_view(const SE3& T_c_w) {
  ViewParams v;
  v.fx = 250.0;
  v.fy = 240.0;
  v.cx = 160.0;
  v.cy = 120.0;
  v.lim_x = v.lim_y = 1.0;
  v.low_pass_px2 = 0.3;
  v.R_c_w = T_c_w.rotation_matrix();
  v.t_c_w = T_c_w.translation();
  return v;
}

/// Depth of maximum response along the ray through (u, v), by definition (no linearisation).
double peak_depth(const ViewParams& view, const Eigen::Vector3d& p_c, const Eigen::Matrix3d& M,
                  double u, double v) {
  const Eigen::Matrix3d M_c = view.R_c_w * M;
  const Eigen::Matrix3d P = (M_c * M_c.transpose()).inverse();
  const Eigen::Vector3d r((u - view.cx) / view.fx, (v - view.cy) / view.fy, 1.0);
  return r.dot(P * p_c) / r.dot(P * r);
}

Eigen::Matrix3d factor(const Eigen::Vector3d& scale, const Eigen::Quaterniond& q) {
  return q.normalized().toRotationMatrix() * scale.asDiagonal();
}

TEST(DepthSlope, IsTheDerivativeOfThePeakDepthAlongTheRay) {
  const ViewParams view =
      test_view(SE3::exp((Vector6d() << 0.1, -0.2, 0.3, 0.2, -0.1, 0.3).finished()));
  const Eigen::Vector3d p_c(0.3, -0.2, 1.7);
  const Eigen::Matrix3d M = factor({0.05, 0.03, 0.002}, Eigen::Quaterniond(0.9, 0.3, -0.2, 0.25));
  const DepthSlopeT<double> s = depth_slope(view, p_c, M);
  ASSERT_TRUE(s.free_x && s.free_y);
  const double u0 = view.fx * p_c.x() / p_c.z() + view.cx,
               v0 = view.fy * p_c.y() / p_c.z() + view.cy;
  EXPECT_NEAR(peak_depth(view, p_c, M, u0, v0), p_c.z(), 1e-12);
  constexpr double h = 1e-3;
  EXPECT_NEAR(
      s.g.x(),
      (peak_depth(view, p_c, M, u0 + h, v0) - peak_depth(view, p_c, M, u0 - h, v0)) / (2 * h),
      1e-8);
  EXPECT_NEAR(
      s.g.y(),
      (peak_depth(view, p_c, M, u0, v0 + h) - peak_depth(view, p_c, M, u0, v0 - h)) / (2 * h),
      1e-8);
  // A sphere at the optical axis faces the camera: no slope.
  const DepthSlopeT<double> sphere =
      depth_slope(test_view(SE3()), Eigen::Vector3d(0, 0, 2),
                  Eigen::Matrix3d(0.1 * Eigen::Matrix3d::Identity()));
  EXPECT_NEAR(sphere.g.norm(), 0.0, 1e-15);
}

/// Scalar test loss L = a . g of one Gaussian (mean p_w, factor from log scales and quaternion,
/// pose T_c_w), so dL/d(everything) comes from one VJP call.
struct SlopeCase {
  Eigen::Vector3d p_w{0.2, -0.1, 1.2};
  Eigen::Vector3d log_s{std::log(0.04), std::log(0.02), std::log(0.003)};
  Eigen::Quaterniond q{0.8, 0.2, -0.4, 0.3};
  SE3 T_c_w = SE3::exp((Vector6d() << 0.1, 0.05, 0.4, 0.15, -0.2, 0.1).finished());
  Eigen::Vector2d a{0.7, -1.3};

  double loss() const {
    const ViewParams view = test_view(T_c_w);
    const Eigen::Vector3d p_c = view.R_c_w * p_w + view.t_c_w;
    return a.dot(depth_slope(view, p_c, factor(log_s.array().exp(), q)).g);
  }
};

void expect_vjp_matches_fd(SlopeCase s, bool expect_clamped) {
  const ViewParams view = test_view(s.T_c_w);
  const Eigen::Vector3d p_c = view.R_c_w * s.p_w + view.t_c_w;
  const Eigen::Vector3d scale = s.log_s.array().exp();
  const Eigen::Matrix3d R = s.q.normalized().toRotationMatrix();
  const Eigen::Matrix3d M = R * scale.asDiagonal();
  const DepthSlopeT<double> slope = depth_slope(view, p_c, M);
  EXPECT_EQ(!(slope.free_x && slope.free_y), expect_clamped);
  Eigen::Vector3d v_p_c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d v_M = Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d A = depth_slope_vjp(view, p_c, M, s.a, v_p_c, v_M);
  constexpr double h = 1e-6;
  const auto fd = [&](auto&& perturb) {
    SlopeCase plus = s, minus = s;
    perturb(plus, h);
    perturb(minus, -h);
    return (plus.loss() - minus.loss()) / (2 * h);
  };
  const double tol = 1e-6 * std::max(1.0, v_p_c.norm());
  // Mean (world): v_p_w = W^T v_p_c.
  const Eigen::Vector3d v_p_w = view.R_c_w.transpose() * v_p_c;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(v_p_w[k], fd([&](SlopeCase& x, double e) { x.p_w[k] += e; }), tol) << "mean " << k;
  }
  // Log scales: dM/dlog s_k = s_k R e_k e_k^T.
  for (int k = 0; k < 3; ++k) {
    const double analytic = scale[k] * R.col(k).dot(v_M.col(k));
    EXPECT_NEAR(analytic, fd([&](SlopeCase& x, double e) { x.log_s[k] += e; }), tol)
        << "scale " << k;
  }
  // Pose, left perturbation: dL/dxi = (v_p_c, p_c x v_p_c + vee(A - A^T)).
  Vector6d v_xi;
  v_xi.head<3>() = v_p_c;
  v_xi.tail<3>() =
      p_c.cross(v_p_c) + Eigen::Vector3d(A(2, 1) - A(1, 2), A(0, 2) - A(2, 0), A(1, 0) - A(0, 1));
  for (int k = 0; k < 6; ++k) {
    const double f = fd([&](SlopeCase& x, double e) {
      Vector6d d = Vector6d::Zero();
      d[k] = e;
      x.T_c_w = SE3::exp(d) * x.T_c_w;
    });
    EXPECT_NEAR(v_xi[k], f, tol) << "pose " << k;
  }
}

TEST(DepthSlope, VjpMatchesFiniteDifferences) {
  expect_vjp_matches_fd(SlopeCase{}, false);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    SlopeCase s;
    s.p_w += 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    s.log_s += Eigen::Vector3d(u(rng), u(rng), u(rng));
    s.q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng) + 1.5);
    s.a = Eigen::Vector2d(u(rng), u(rng));
    const ViewParams view = test_view(s.T_c_w);
    const Eigen::Vector3d p_c = view.R_c_w * s.p_w + view.t_c_w;
    const DepthSlopeT<double> g = depth_slope(view, p_c, factor(s.log_s.array().exp(), s.q));
    expect_vjp_matches_fd(s, !(g.free_x && g.free_y));
  }
}

TEST(DepthSlope, GrazingPlaneIsClampedAndStillDifferentiable) {
  SlopeCase s;
  // A thin disc almost edge-on to the camera: rotate its normal (third axis) towards x.
  s.log_s = {std::log(0.05), std::log(0.05), std::log(1e-4)};
  s.q = Eigen::Quaterniond(Eigen::AngleAxisd(1.52, Eigen::Vector3d::UnitY())) *
        Eigen::Quaterniond(s.T_c_w.rotation_matrix()).conjugate();
  s.p_w = s.T_c_w.inverse() * Eigen::Vector3d(0.0, 0.05, 1.5);
  expect_vjp_matches_fd(s, true);
}

TEST(DepthSlope, IsotropicScaleDoesNotChangeTheSlope) {
  SlopeCase s;
  s.log_s = Eigen::Vector3d::Constant(std::log(0.05));
  const ViewParams view = test_view(s.T_c_w);
  const Eigen::Vector3d p_c = view.R_c_w * s.p_w + view.t_c_w;
  const Eigen::Matrix3d M = factor(s.log_s.array().exp(), s.q);
  Eigen::Vector3d v_p_c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d v_M = Eigen::Matrix3d::Zero();
  depth_slope_vjp(view, p_c, M, s.a, v_p_c, v_M);
  // d/dlog s of a uniform scaling: sum_k s_k R_k . v_M_k = trace(M^T v_M) = 0.
  EXPECT_NEAR((M.transpose() * v_M).trace(), 0.0, 1e-9);
}

}  // namespace
}  // namespace splatmap::raster
