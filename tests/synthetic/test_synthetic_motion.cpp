// Ground-truth motion: the camera trajectory's smoothness and speeds, and the moving person with
// its mask.
#include <gtest/gtest.h>

#include <numbers>
#include <tuple>

#include "synthetic_test_util.hpp"

namespace splatmap {
namespace {

constexpr double kRateHz = 30.0;
constexpr int kFrames = 300;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

TEST(SyntheticTrajectory, StaysInsideTheRoomAwayFromFurniture) {
  SyntheticSource source(SyntheticConfig{});
  const synthetic::Scene& scene = source.scene();
  for (int i = 0; i < kFrames; ++i) {
    const SE3 T_w_c = SyntheticSource::pose_at(i / kRateHz);
    const Eigen::Vector3d p = T_w_c.translation();
    EXPECT_LT(test::box_surface_offset(scene.room, scene.room.center_w, p), -0.5) << i;
    for (const auto& box : scene.furniture) {
      EXPECT_GT(test::box_surface_offset(box, box.center_w, p), 0.3) << i;
    }
    // Hand-held and upright: optical y (down) close to -z_w, looking level or slightly down.
    const Eigen::Matrix3d R = T_w_c.rotation_matrix();
    EXPECT_LT(R.col(1).z(), -0.9) << i;
    EXPECT_LT(R.col(2).z(), 0.0) << i;
    EXPECT_GT(R.col(2).z(), -0.5) << i;
  }
}

TEST(SyntheticTrajectory, IsSmoothWithHandHeldSpeeds) {
  std::vector<Eigen::Vector3d> vel, omega;  // per frame, world m/s and body rad/s
  for (int i = 0; i + 1 < kFrames; ++i) {
    const SE3 a = SyntheticSource::pose_at(i / kRateHz),
              b = SyntheticSource::pose_at((i + 1) / kRateHz);
    vel.push_back((b.translation() - a.translation()) * kRateHz);
    omega.push_back(so3_log(a.rotation().inverse() * b.rotation()) * kRateHz);
  }
  double speed_sum = 0, rate_sum = 0, max_speed = 0, max_rate = 0, max_acc = 0, max_ang_acc = 0;
  for (size_t i = 0; i < vel.size(); ++i) {
    speed_sum += vel[i].norm();
    rate_sum += omega[i].norm();
    max_speed = std::max(max_speed, vel[i].norm());
    max_rate = std::max(max_rate, omega[i].norm());
    if (i == 0) continue;
    max_acc = std::max(max_acc, (vel[i] - vel[i - 1]).norm() * kRateHz);
    max_ang_acc = std::max(max_ang_acc, (omega[i] - omega[i - 1]).norm() * kRateHz);
  }
  const double n = static_cast<double>(vel.size());
  EXPECT_GT(speed_sum / n, 0.3);
  EXPECT_LT(speed_sum / n, 0.6);
  EXPECT_LT(max_speed, 0.8);
  EXPECT_GT(rate_sum / n * kRadToDeg, 15.0);
  EXPECT_LT(rate_sum / n * kRadToDeg, 40.0);
  EXPECT_LT(max_rate * kRadToDeg, 60.0);
  EXPECT_LT(max_acc, 3.0) << "m/s^2: no jumps";
  EXPECT_LT(max_ang_acc * kRadToDeg, 300.0) << "deg/s^2: no jumps";
}

TEST(SyntheticMovingObject, MaskMarksExactlyThePersonInFrontOfTheStaticScene) {
  SyntheticConfig config;
  config.moving_object = true;
  SyntheticSource dynamic(config);
  config.moving_object = false;
  SyntheticSource still(config);
  RgbdFrame f, s;
  int frames_with_person = 0;
  for (int i = 0; i < kFrames; i += 10) {
    const double t_s = i / kRateHz;
    dynamic.render(SyntheticSource::pose_at(t_s), t_s, f);
    still.render(SyntheticSource::pose_at(t_s), t_s, s);
    ASSERT_EQ(f.mask.type(), CV_8UC1);
    EXPECT_TRUE(s.mask.empty());
    int masked = 0;
    for (int v = 0; v < f.height(); ++v) {
      for (int u = 0; u < f.width(); ++u) {
        const uint8_t m = f.mask.at<uint8_t>(v, u);
        ASSERT_TRUE(m == 0 || m == 255);
        const float z = f.depth_m.at<float>(v, u), z_static = s.depth_m.at<float>(v, u);
        if (m == 255) {
          ++masked;
          EXPECT_LT(z, z_static) << "person pixel not in front, frame " << i;
        } else {
          ASSERT_EQ(z, z_static) << "unmasked pixel changed, frame " << i;
          ASSERT_EQ(f.rgb.at<cv::Vec3b>(v, u), s.rgb.at<cv::Vec3b>(v, u));
        }
      }
    }
    if (masked > 1000) ++frames_with_person;
  }
  EXPECT_GE(frames_with_person, 5);
  EXPECT_LT(frames_with_person, kFrames / 10) << "the person also leaves the view";
}

TEST(SyntheticMovingObject, MaskedPixelsLieOnThePersonWhereItIsAtThatTime) {
  SyntheticConfig config;
  config.moving_object = true;
  SyntheticSource source(config);
  const synthetic::SceneBox& person = source.scene().person;
  const double t_a = 4.5, t_b = 5.5;
  const Eigen::Vector3d c_a = source.person_center_at(t_a), c_b = source.person_center_at(t_b);
  EXPECT_GT((c_b - c_a).norm(), 0.5) << "walks about 1 m/s";
  RgbdFrame f;
  for (const auto& [t_s, here, there] : {std::tuple{t_a, c_a, c_b}, std::tuple{t_b, c_b, c_a}}) {
    source.render(SyntheticSource::pose_at(t_s), t_s, f);
    int masked = 0, also_there = 0;
    for (int v = 0; v < f.height(); v += 2) {
      for (int u = 0; u < f.width(); u += 2) {
        if (f.mask.at<uint8_t>(v, u) == 0) continue;
        ++masked;
        const Eigen::Vector3d p_w = test::world_point(f, u, v);
        EXPECT_NEAR(test::box_surface_offset(person, here, p_w), 0.0, 1e-3) << "t_s " << t_s;
        if (std::abs(test::box_surface_offset(person, there, p_w)) < 0.01) ++also_there;
      }
    }
    EXPECT_GT(masked, 500) << "person visible at t_s " << t_s;
    EXPECT_LT(also_there, masked / 10) << "the person has moved";
  }
}

}  // namespace
}  // namespace splatmap
