#include "core/raster/covariance.hpp"

#include <cmath>

namespace splatmap::raster {
namespace {

Eigen::Vector4d load_quat(const float* quat) {  // quat: [4]
  return Eigen::Vector4d(quat[0], quat[1], quat[2], quat[3]);
}

Eigen::Vector3d load_scale(const float* log_scale) {  // log_scale: [3]
  return Eigen::Vector3d(std::exp(static_cast<double>(log_scale[0])),
                         std::exp(static_cast<double>(log_scale[1])),
                         std::exp(static_cast<double>(log_scale[2])));
}

}  // namespace

Eigen::Matrix3d quat_to_rotation(const Eigen::Vector4d& qn) {
  const double w = qn[0], x = qn[1], y = qn[2], z = qn[3];
  Eigen::Matrix3d R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

Covariance covariance(const float* quat, const float* log_scale) {
  Covariance c;
  const Eigen::Vector4d q = load_quat(quat);
  c.q_norm = q.norm();
  c.qn = q / c.q_norm;
  c.R = quat_to_rotation(c.qn);
  c.scale = load_scale(log_scale);
  c.M = c.R * c.scale.asDiagonal();
  return c;
}

void covariance_vjp(const Covariance& cov, const Eigen::Matrix3d& v_M, float* v_quat,
                    float* v_log_scale) {
  const Eigen::Vector4d& qn = cov.qn;
  const Eigen::Vector3d& s = cov.scale;
  const Eigen::Matrix3d& R = cov.R;
  // M = R S.
  const Eigen::Matrix3d v_R = v_M * s.asDiagonal();
  for (int j = 0; j < 3; ++j) {
    v_log_scale[j] = static_cast<float>(v_M.col(j).dot(R.col(j)) * s[j]);
  }
  const double w = qn[0], x = qn[1], y = qn[2], z = qn[3];
  const Eigen::Matrix3d& g = v_R;
  // dL/dqn = sum_ij v_R_ij dR_ij/dqn (derivatives of quat_to_rotation).
  const Eigen::Vector4d v_qn(
      2 * (-z * g(0, 1) + y * g(0, 2) + z * g(1, 0) - x * g(1, 2) - y * g(2, 0) + x * g(2, 1)),
      2 * (y * g(0, 1) + z * g(0, 2) + y * g(1, 0) - 2 * x * g(1, 1) - w * g(1, 2) + z * g(2, 0) +
           w * g(2, 1) - 2 * x * g(2, 2)),
      2 * (-2 * y * g(0, 0) + x * g(0, 1) + w * g(0, 2) + x * g(1, 0) + z * g(1, 2) - w * g(2, 0) +
           z * g(2, 1) - 2 * y * g(2, 2)),
      2 * (-2 * z * g(0, 0) - w * g(0, 1) + x * g(0, 2) + w * g(1, 0) - 2 * z * g(1, 1) +
           y * g(1, 2) + x * g(2, 0) + y * g(2, 1)));
  // qn = q / |q|: v_q = (v_qn - qn (qn . v_qn)) / |q|.
  const Eigen::Vector4d v_q = (v_qn - qn * qn.dot(v_qn)) / cov.q_norm;
  for (int k = 0; k < 4; ++k) v_quat[k] = static_cast<float>(v_q[k]);
}

}  // namespace splatmap::raster
