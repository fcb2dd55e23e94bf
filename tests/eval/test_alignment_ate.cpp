#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/eval/alignment.hpp"
#include "core/eval/ate.hpp"
#include "core/eval/error_stats.hpp"
#include "tests/eval/synthetic_trajectory.hpp"

namespace splatmap {
namespace {

using test::left_multiplied;
using test::lissajous_trajectory;

const SE3 kT_est_ref(so3_exp(Eigen::Vector3d(0.4, -1.1, 2.0)), Eigen::Vector3d(3.0, -2.0, 0.5));

Eigen::Matrix3Xd random_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

void expect_rotation(const Eigen::Matrix3d& R) {
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(Umeyama, RecoversRigidTransform) {
  const Eigen::Matrix3Xd p_est = random_points(20, 1);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.3, 2.5, -0.7)).toRotationMatrix();
  const Eigen::Vector3d t(1.0, -4.0, 2.0);
  const Eigen::Matrix3Xd p_ref = (R * p_est).colwise() + t;
  auto T = umeyama_alignment(p_est, p_ref, false);
  ASSERT_TRUE(T) << T.error().to_string();
  EXPECT_LT((T->R_ref_est - R).norm(), 1e-10);
  EXPECT_LT((T->t_ref_est - t).norm(), 1e-10);
  EXPECT_EQ(T->scale, 1.0);
}

TEST(Umeyama, RecoversSimilarityWithScale) {
  const Eigen::Matrix3Xd p_est = random_points(20, 2);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(-1.0, 0.2, 0.9)).toRotationMatrix();
  const Eigen::Vector3d t(0.5, 0.5, -3.0);
  const double s = 2.7;
  const Eigen::Matrix3Xd p_ref = (s * R * p_est).colwise() + t;
  auto T = umeyama_alignment(p_est, p_ref, true);
  ASSERT_TRUE(T);
  EXPECT_NEAR(T->scale, s, 1e-10);
  EXPECT_LT((T->R_ref_est - R).norm(), 1e-10);
  EXPECT_LT((T->t_ref_est - t).norm(), 1e-10);
}

TEST(Umeyama, NeverReturnsAReflection) {
  const Eigen::Matrix3d mirror = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal();
  // Non-planar points: the best orthogonal map is the mirror itself (det -1).
  const Eigen::Matrix3Xd p_est = random_points(30, 3);
  auto T = umeyama_alignment(p_est, mirror * p_est, false);
  ASSERT_TRUE(T);
  expect_rotation(T->R_ref_est);
  // Planar points (z = 0) mirrored in y: a rotation by pi about x fits them exactly.
  Eigen::Matrix3Xd planar = random_points(30, 4);
  planar.row(2).setZero();
  const Eigen::Matrix3d flip_y = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  auto Tp = umeyama_alignment(planar, flip_y * planar, false);
  ASSERT_TRUE(Tp);
  expect_rotation(Tp->R_ref_est);
  EXPECT_LT((Tp->R_ref_est * planar - flip_y * planar).norm(), 1e-10);
}

TEST(Umeyama, RejectsTooFewOrCollinearPoints) {
  EXPECT_FALSE(umeyama_alignment(random_points(2, 5), random_points(2, 6), false));
  Eigen::Matrix3Xd line(3, 10);
  for (int i = 0; i < 10; ++i) line.col(i) = Eigen::Vector3d(1, 2, 3) * i;
  auto T = umeyama_alignment(line, line, false);
  ASSERT_FALSE(T);
  EXPECT_EQ(T.error().code, ErrorCode::kInvalidArgument);
}

TEST(ErrorStats, MatchesNumpyDefinitions) {
  const ErrorStats s = compute_error_stats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);  // mean of the two middle values
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(compute_error_stats({5.0, 1.0, 2.0}).median, 2.0);
}

TEST(Ate, RigidlyMovedTrajectoryHasZeroErrorAfterAlignment) {
  const Trajectory ref = lissajous_trajectory(200, 0.05);
  const Trajectory est = left_multiplied(ref, kT_est_ref);
  auto ate = compute_ate(ref, est);
  ASSERT_TRUE(ate) << ate.error().to_string();
  EXPECT_EQ(ate->error_m.count, 200u);
  EXPECT_LT(ate->error_m.max, 1e-9);
  const SE3 T_ref_est = kT_est_ref.inverse();
  EXPECT_LT((ate->T_ref_est.R_ref_est - T_ref_est.rotation_matrix()).norm(), 1e-9);
  EXPECT_LT((ate->T_ref_est.t_ref_est - T_ref_est.translation()).norm(), 1e-9);
  // Unaligned, the error is the displacement of the world frames.
  auto raw = compute_ate(ref, est, AteConfig{.align = false});
  ASSERT_TRUE(raw);
  EXPECT_GT(raw->error_m.min, 0.5);
}

TEST(Ate, Sim3AlignmentRemovesScale) {
  const Trajectory ref = lissajous_trajectory(200, 0.05);
  Trajectory est = left_multiplied(ref, kT_est_ref);
  const double est_scale = 0.4;  // est = 0.4 * (T ref): reference = 2.5 * R est + t
  for (StampedPose& p : est) p.T_w_c = SE3(p.T_w_c.rotation(), est_scale * p.T_w_c.translation());
  auto se3 = compute_ate(ref, est);
  auto sim3 = compute_ate(ref, est, AteConfig{.with_scale = true});
  ASSERT_TRUE(se3 && sim3);
  EXPECT_GT(se3->error_m.rmse, 0.1);
  EXPECT_LT(sim3->error_m.max, 1e-9);
  EXPECT_NEAR(sim3->T_ref_est.scale, 1.0 / est_scale, 1e-9);
}

TEST(Ate, KnownOffsetsGiveTheirStatisticsUnaligned) {
  const Trajectory ref = lissajous_trajectory(40, 0.1);
  Trajectory est = ref;
  for (size_t i = 0; i < est.size(); ++i) {
    const double norm_m = 0.01 * static_cast<double>(1 + i % 4);  // 1, 2, 3, 4 cm
    const Eigen::Vector3d dir = Eigen::Vector3d(std::cos(i), std::sin(i), 0.5).normalized();
    est[i].T_w_c = SE3(est[i].T_w_c.rotation(), est[i].T_w_c.translation() + norm_m * dir);
  }
  auto ate = compute_ate(ref, est, AteConfig{.align = false});
  ASSERT_TRUE(ate);
  EXPECT_NEAR(ate->error_m.rmse, 0.01 * std::sqrt(7.5), 1e-12);
  EXPECT_NEAR(ate->error_m.mean, 0.025, 1e-12);
  EXPECT_NEAR(ate->error_m.median, 0.025, 1e-12);
  EXPECT_NEAR(ate->error_m.max, 0.04, 1e-12);
  EXPECT_NEAR(ate->error_m.min, 0.01, 1e-12);
  EXPECT_NEAR(ate->error_m.std, 0.01 * std::sqrt(1.25), 1e-12);
}

TEST(Ate, GaussianNoiseGivesExpectedRmse) {
  const double sigma_m = 0.01;  // per axis: expected RMSE sigma * sqrt(3)
  const Trajectory ref = lissajous_trajectory(4000, 0.01);
  Trajectory est = left_multiplied(ref, kT_est_ref);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, sigma_m);
  for (StampedPose& p : est) {
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    p.T_w_c = SE3(p.T_w_c.rotation(), p.T_w_c.translation() + n);
  }
  auto ate = compute_ate(ref, est);
  ASSERT_TRUE(ate);
  EXPECT_NEAR(ate->error_m.rmse, sigma_m * std::sqrt(3.0), 0.03 * sigma_m * std::sqrt(3.0));
}

TEST(Ate, AssociatesWithinTheTimeTolerance) {
  const Trajectory ref = lissajous_trajectory(50, 0.1);
  Trajectory late = ref;
  for (StampedPose& p : late) p.t_s += 0.01;
  auto ok = compute_ate(ref, late);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->error_m.count, 50u);
  for (StampedPose& p : late) p.t_s += 0.02;  // now 0.03 s late
  EXPECT_FALSE(compute_ate(ref, late));
  EXPECT_TRUE(compute_ate(ref, late, AteConfig{.max_diff_s = 0.04}));
}

TEST(Ate, FailsForFewPairsOrBadConfig) {
  const Trajectory ref = lissajous_trajectory(50, 0.1);
  const Trajectory two(ref.begin(), ref.begin() + 2);
  auto few = compute_ate(ref, two);
  ASSERT_FALSE(few);
  EXPECT_EQ(few.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(few.error().detail.find("only 2"), std::string::npos);
  EXPECT_FALSE(compute_ate(ref, ref, AteConfig{.max_diff_s = -1.0}));
  EXPECT_FALSE(compute_ate(ref, ref, AteConfig{.align = false, .with_scale = true}));
}

}  // namespace
}  // namespace splatmap
