#include <gtest/gtest.h>

#include <numbers>

#include "core/eval/rpe.hpp"
#include "tests/eval/synthetic_trajectory.hpp"

namespace splatmap {
namespace {

using test::left_multiplied;
using test::lissajous_trajectory;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Stamps k / 8 s (exact in binary), so a 1 s delta spans exactly 8 samples.
Trajectory reference() { return lissajous_trajectory(81, 0.125); }

// Adds a world-frame drift of drift_m_per_s: E = (I, R_j^T dt d), so |E.t| = dt |d|.
Trajectory with_translation_drift(const Trajectory& ref, const Eigen::Vector3d& drift_m_per_s) {
  Trajectory est = ref;
  for (StampedPose& p : est) {
    const double dt_s = p.t_s - ref.front().t_s;
    p.T_w_c = SE3(p.T_w_c.rotation(), p.T_w_c.translation() + dt_s * drift_m_per_s);
  }
  return est;
}

TEST(Rpe, GlobalTransformOfTheEstimateDoesNotMatter) {
  const Trajectory ref = reference();
  const SE3 T(so3_exp(Eigen::Vector3d(0.5, 1.0, -2.0)), Eigen::Vector3d(4.0, 5.0, 6.0));
  auto rpe = compute_rpe(ref, left_multiplied(ref, T));
  ASSERT_TRUE(rpe) << rpe.error().to_string();
  EXPECT_EQ(rpe->translation_m.count, 81u - 8u);  // the last 8 poses have no partner 1 s later
  EXPECT_LT(rpe->translation_m.max, 1e-9);
  EXPECT_LT(rpe->rotation_deg.max, 1e-6);
}

TEST(Rpe, ConstantTranslationDriftPerSecond) {
  const Trajectory ref = reference();
  const Eigen::Vector3d drift_m_per_s(0.03, -0.04, 0.0);  // 5 cm/s
  auto rpe = compute_rpe(ref, with_translation_drift(ref, drift_m_per_s));
  ASSERT_TRUE(rpe);
  EXPECT_NEAR(rpe->translation_m.rmse, 0.05, 1e-9);
  EXPECT_NEAR(rpe->translation_m.min, 0.05, 1e-9);
  EXPECT_NEAR(rpe->translation_m.max, 0.05, 1e-9);
  EXPECT_LT(rpe->rotation_deg.max, 1e-6);
  auto two_s =
      compute_rpe(ref, with_translation_drift(ref, drift_m_per_s), RpeConfig{.delta_s = 2.0});
  ASSERT_TRUE(two_s);
  EXPECT_NEAR(two_s->translation_m.mean, 0.10, 1e-9);
  EXPECT_EQ(two_s->translation_m.count, 81u - 16u);
}

TEST(Rpe, ConstantRotationDriftPerSecond) {
  // P(t) = Rz(w t) G(t): E = G_j^-1 Rz(w dt) G_j, whose angle is w dt whatever G_j is.
  const Trajectory ref = reference();
  const double drift_deg_per_s = 2.0;
  Trajectory est = ref;
  for (StampedPose& p : est) {
    const double angle_rad = drift_deg_per_s * kDegToRad * (p.t_s - ref.front().t_s);
    p.T_w_c = SE3(so3_exp(Eigen::Vector3d(0.0, 0.0, angle_rad)), Eigen::Vector3d::Zero()) * p.T_w_c;
  }
  auto rpe = compute_rpe(ref, est);
  ASSERT_TRUE(rpe);
  EXPECT_NEAR(rpe->rotation_deg.min, 2.0, 1e-9);
  EXPECT_NEAR(rpe->rotation_deg.max, 2.0, 1e-9);
  EXPECT_NEAR(rpe->rotation_deg.median, 2.0, 1e-9);
}

TEST(Rpe, PairsEachPoseWithTheFirstOneAtLeastDeltaLater) {
  // Irregular stamps: partners 0 -> 1.0, 0.4 -> 1.6, 0.9 -> 2.5, 1.0 -> 2.5; 1.6 has none.
  Trajectory ref;
  for (double t : {0.0, 0.4, 0.9, 1.0, 1.6, 2.5}) ref.push_back({t, SE3()});
  auto rpe = compute_rpe(ref, with_translation_drift(ref, Eigen::Vector3d(0.1, 0.0, 0.0)));
  ASSERT_TRUE(rpe);
  EXPECT_EQ(rpe->translation_m.count, 4u);
  EXPECT_NEAR(rpe->translation_m.min, 0.10, 1e-12);
  EXPECT_NEAR(rpe->translation_m.max, 0.16, 1e-12);
  EXPECT_NEAR(rpe->translation_m.mean, (0.10 + 0.12 + 0.16 + 0.15) / 4.0, 1e-12);
}

TEST(Rpe, ErrorIsTheRelativeEstimateSeenFromTheRelativeReference) {
  // Both move 1 m along x; the estimate also turns 90 deg about z on arrival. E = G_rel^-1 P_rel
  // is the pure turn (0 m); the other order, P_rel G_rel^-1, would give sqrt(2) m.
  const Trajectory ref{{0.0, SE3()},
                       {1.0, SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d::UnitX())}};
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  const Trajectory est{{0.0, SE3()}, {1.0, SE3(turn, Eigen::Vector3d::UnitX())}};
  auto rpe = compute_rpe(ref, est);
  ASSERT_TRUE(rpe);
  EXPECT_EQ(rpe->translation_m.count, 1u);
  EXPECT_NEAR(rpe->translation_m.max, 0.0, 1e-12);
  EXPECT_NEAR(rpe->rotation_deg.max, 90.0, 1e-9);
}

TEST(Rpe, FailsWithoutPairsOrWithBadConfig) {
  const Trajectory ref = lissajous_trajectory(5, 0.125);  // 0.5 s long
  auto none = compute_rpe(ref, ref);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kInvalidArgument);
  EXPECT_TRUE(compute_rpe(ref, ref, RpeConfig{.delta_s = 0.25}));
  EXPECT_FALSE(compute_rpe(ref, ref, RpeConfig{.delta_s = 0.0}));
  EXPECT_FALSE(compute_rpe(ref, ref, RpeConfig{.max_diff_s = -0.1}));
}

}  // namespace
}  // namespace splatmap
