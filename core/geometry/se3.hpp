#pragma once
// Rigid transform in SE(3). Name instances by their frames: T_w_c maps camera points to world,
// p_w = T_w_c * p_c. The tangent vector is xi = (rho, phi): translation part first, then rotation
// (axis-angle), so exp(xi) = [exp(phi^) V(phi) rho; 0 1] (Sophus convention).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace splatmap {

using Vector6d = Eigen::Matrix<double, 6, 1>;

class SE3 {
 public:
  SE3() = default;
  SE3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);
  SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
  explicit SE3(const Eigen::Matrix4d& T);

  static SE3 identity() { return SE3(); }
  /// Like SE3(q, t), but keeps q's coefficients as they are (no renormalisation), so a stored
  /// rotation reads back bit for bit. q must have unit norm (checked to 1e-9).
  static SE3 from_unit_quaternion(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);
  /// Exponential map from se(3), xi = (rho, phi).
  static SE3 exp(const Vector6d& xi);
  /// Logarithm to se(3), inverse of exp for rotation angles in [0, pi].
  Vector6d log() const;

  SE3 inverse() const;
  SE3 operator*(const SE3& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }

  const Eigen::Quaterniond& rotation() const { return q_; }
  Eigen::Matrix3d rotation_matrix() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Matrix4d matrix() const;

  /// Rotation angle of this transform in radians, in [0, pi].
  double angle() const;

 private:
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();  // always unit norm
  Eigen::Vector3d t_ = Eigen::Vector3d::Zero();
};

/// Geodesic interpolation: a * exp(s * log(a^-1 * b)); s = 0 gives a, s = 1 gives b.
SE3 interpolate(const SE3& a, const SE3& b, double s);

/// Skew-symmetric matrix [v]x with [v]x * w = v x w.
Eigen::Matrix3d hat(const Eigen::Vector3d& v);

/// SO(3) exponential (Rodrigues) and logarithm, with small-angle series.
Eigen::Quaterniond so3_exp(const Eigen::Vector3d& phi);
Eigen::Vector3d so3_log(const Eigen::Quaterniond& q);

}  // namespace splatmap
