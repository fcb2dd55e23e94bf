#include "core/map/covariance_factor.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace splatmap {

ScaleRotation factor_covariance(const Eigen::Matrix3d& sigma) {
  // computeDirect: closed form for 3x3, no iteration, no allocation.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(sigma);
  Eigen::Matrix3d R = eig.eigenvectors();
  if (R.determinant() < 0.0) R.col(2) = -R.col(2);  // a rotation, not a reflection
  const Eigen::Quaterniond q(R);
  ScaleRotation out;
  const double min_var = kMinCovarianceStdM * kMinCovarianceStdM;
  for (int k = 0; k < 3; ++k) {
    out.log_scale[k] = static_cast<float>(0.5 * std::log(std::max(eig.eigenvalues()[k], min_var)));
  }
  const Eigen::Quaterniond qn = q.normalized();
  out.quat = Eigen::Vector4f(static_cast<float>(qn.w()), static_cast<float>(qn.x()),
                             static_cast<float>(qn.y()), static_cast<float>(qn.z()));
  return out;
}

Eigen::Matrix3d covariance_of(const Eigen::Vector3f& log_scale, const Eigen::Vector4f& quat) {
  const Eigen::Quaterniond q(quat[0], quat[1], quat[2], quat[3]);
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  const Eigen::Vector3d s = log_scale.cast<double>().array().exp().matrix();
  return R * s.array().square().matrix().asDiagonal() * R.transpose();
}

}  // namespace splatmap
