#pragma once
// Stage 1 of the rasterizer: 3D covariance factor from the stored Gaussian parameters, and its
// VJP. Sigma = M M^T with M = R S, S = diag(exp(log_scale)), R from the normalised quaternion
// (w, x, y, z). The projection uses M directly (Sigma2d = (T M)(T M)^T), so Sigma is never formed.

#include <Eigen/Core>

namespace splatmap::raster {

/// Rotation matrix of the unit quaternion qn = (w, x, y, z). S: float or double.
template <typename S>
Eigen::Matrix<S, 3, 3> quat_to_rotation(const Eigen::Matrix<S, 4, 1>& qn);

/// Covariance factor of one Gaussian with the intermediates its VJP reuses. The forward pass
/// uses float; the backward uses double (the VJP is double only).
template <typename S>
struct CovarianceT {
  Eigen::Matrix<S, 4, 1> qn;     ///< normalised quaternion
  S q_norm = 1;                  ///< norm of the stored quaternion
  Eigen::Matrix<S, 3, 3> R;      ///< rotation of qn
  Eigen::Matrix<S, 3, 1> scale;  ///< exp(log_scale)
  Eigen::Matrix<S, 3, 3> M;      ///< R S, Sigma = M M^T
};
using Covariance = CovarianceT<double>;

template <typename S>
CovarianceT<S> covariance(const float* quat,        // [4] (w, x, y, z), any non-zero norm
                          const float* log_scale);  // [3]

/// VJP of covariance(): v_M is the matrix gradient dL/dM_ij. Writes dL/dquat (w.r.t. the
/// unnormalised quaternion) and dL/dlog_scale.
void covariance_vjp(const Covariance& cov, const Eigen::Matrix3d& v_M,
                    float* v_quat,        // [4] output
                    float* v_log_scale);  // [3] output

}  // namespace splatmap::raster
