#include "drivers/synthetic/motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace splatmap::synthetic {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Camera loop: ellipse around the room centre, starting on the -x side, counter-clockwise.
constexpr double kLoopRadiusXM = 1.5;               // ellipse semi-axis along world x
constexpr double kLoopRadiusYM = 1.0;               // ellipse semi-axis along world y
constexpr double kLoopPeriodS = 20.0;               // time for one loop
constexpr double kLoopStartRad = std::numbers::pi;  // start angle on the ellipse
constexpr double kHeightM = 1.45;                   // mean camera height above the floor
constexpr double kBobM = 0.08;                      // slow height variation amplitude
constexpr double kBobPeriodS = 9.0;
constexpr double kLookBeyond = 0.8;     // look-at point: this far past the centre, times the
                                        // camera's horizontal offset (views span the room)
constexpr double kTargetHeightM = 1.0;  // look-at point height
constexpr double kTargetDriftM = 0.25;  // slow wander of the look-at point
constexpr double kTargetDriftPeriodS = 13.0;
constexpr double kRollBiasRad = 0.03;  // a hand-held camera is rarely level
constexpr double kRollSwayRad = 0.04;
constexpr double kRollPeriodS = 7.0;

// Hand shake: a sum of sines per axis, with incommensurate frequencies.
struct Sine {
  double amplitude;
  double freq_hz;
};
constexpr std::array<Sine, 3> kShakePositionM = {{{0.008, 0.9}, {0.004, 1.7}, {0.002, 2.9}}};
constexpr std::array<Sine, 3> kShakeRotationRad = {{{0.012, 0.6}, {0.006, 1.3}, {0.003, 2.3}}};
constexpr double kAxisPhaseRad = 1.3;  // phase offset between axes
constexpr double kTermPhaseRad = 2.1;  // phase offset between terms

// Person: sinusoidal walk along x.
constexpr double kWalkAmplitudeM = 1.2;
constexpr double kWalkPeriodS = 7.0;
constexpr double kWalkCentreTimeS = 5.0;  // passes its rest position (moving) at this time

Eigen::Vector3d shake(const std::array<Sine, 3>& terms, double t_s) {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int axis = 0; axis < 3; ++axis) {
    for (size_t k = 0; k < terms.size(); ++k) {
      const double phase = axis * kAxisPhaseRad + static_cast<double>(k) * kTermPhaseRad;
      out[axis] += terms[k].amplitude * std::sin(kTwoPi * terms[k].freq_hz * t_s + phase);
    }
  }
  return out;
}

}  // namespace

SE3 camera_pose_at(double t_s) {
  const double theta = kLoopStartRad + kTwoPi * t_s / kLoopPeriodS;
  const Eigen::Vector3d p_w =
      Eigen::Vector3d(kLoopRadiusXM * std::cos(theta), kLoopRadiusYM * std::sin(theta),
                      kHeightM + kBobM * std::sin(kTwoPi * t_s / kBobPeriodS)) +
      shake(kShakePositionM, t_s);
  const double drift = kTwoPi * t_s / kTargetDriftPeriodS;
  const Eigen::Vector3d target_w =
      Eigen::Vector3d(-kLookBeyond * p_w.x(), -kLookBeyond * p_w.y(), kTargetHeightM) +
      kTargetDriftM * Eigen::Vector3d(std::sin(drift), std::cos(drift), 0.0);

  const Eigen::Vector3d z_w = (target_w - p_w).normalized();
  const Eigen::Vector3d x_w = z_w.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y_w = z_w.cross(x_w);
  Eigen::Matrix3d R_w_look;
  R_w_look << x_w, y_w, z_w;

  Eigen::Vector3d phi_c = shake(kShakeRotationRad, t_s);
  phi_c.z() += kRollBiasRad + kRollSwayRad * std::sin(kTwoPi * t_s / kRollPeriodS);
  const Eigen::Quaterniond q_w_c = Eigen::Quaterniond(R_w_look) * so3_exp(phi_c);
  return SE3(q_w_c.normalized(), p_w);
}

Eigen::Vector3d person_approach_offset_at(double t_s, const Eigen::Vector3d& rest_w) {
  constexpr double kInFrontM = 0.55;
  constexpr double kApproachAtS = 4.0;  // where the camera is when the person arrives
  auto smooth = [](double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
  };
  const double s = t_s < 5.5 ? smooth((t_s - 1.0) / 3.0) : 1.0 - smooth((t_s - 7.0) / 2.0);
  const SE3 T_w_c = camera_pose_at(kApproachAtS);
  const Eigen::Vector3d forward = T_w_c.rotation_matrix().col(2);
  Eigen::Vector3d target = T_w_c.translation() + kInFrontM * forward;
  target.z() = rest_w.z();
  return s * (target - rest_w);
}

Eigen::Vector3d person_offset_at(double t_s) {
  const double phase = kTwoPi * (t_s - kWalkCentreTimeS) / kWalkPeriodS;
  return {kWalkAmplitudeM * std::sin(phase), 0.0, 0.0};
}

}  // namespace splatmap::synthetic
