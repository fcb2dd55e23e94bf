#include "core/raster/covariance.hpp"

#include <cmath>

namespace splatmap::raster {
namespace {

template <typename S>
Eigen::Matrix<S, 4, 1> load_quat(const float* quat) {  // quat: [4]
  return Eigen::Matrix<S, 4, 1>(quat[0], quat[1], quat[2], quat[3]);
}

template <typename S>
Eigen::Matrix<S, 3, 1> load_scale(const float* log_scale) {  // log_scale: [3]
  return Eigen::Matrix<S, 3, 1>(std::exp(static_cast<S>(log_scale[0])),
                                std::exp(static_cast<S>(log_scale[1])),
                                std::exp(static_cast<S>(log_scale[2])));
}

}  // namespace

template <typename S>
Eigen::Matrix<S, 3, 3> quat_to_rotation(const Eigen::Matrix<S, 4, 1>& qn) {
  const S w = qn[0], x = qn[1], y = qn[2], z = qn[3];
  Eigen::Matrix<S, 3, 3> R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

template <typename S>
CovarianceT<S> covariance(const float* quat, const float* log_scale) {
  CovarianceT<S> c;
  const Eigen::Matrix<S, 4, 1> q = load_quat<S>(quat);
  c.q_norm = q.norm();
  c.qn = q / c.q_norm;
  c.R = quat_to_rotation<S>(c.qn);
  c.scale = load_scale<S>(log_scale);
  c.M = c.R * c.scale.asDiagonal();
  return c;
}

template Eigen::Matrix3f quat_to_rotation<float>(const Eigen::Vector4f& qn);
template Eigen::Matrix3d quat_to_rotation<double>(const Eigen::Vector4d& qn);
template CovarianceT<float> covariance<float>(const float* quat, const float* log_scale);
template CovarianceT<double> covariance<double>(const float* quat, const float* log_scale);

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
