#pragma once
// Stage 1 of the rasterizer: 3D covariance factor from the stored Gaussian parameters, and its
// VJP. Sigma = M M^T with M = R S, S = diag(exp(log_scale)), R from the normalised quaternion
// (w, x, y, z). The projection uses M directly (Sigma2d = (T M)(T M)^T), so Sigma is never formed.

#include <Eigen/Core>

namespace splatmap::raster {

/// Rotation matrix of the unit quaternion qn = (w, x, y, z).
Eigen::Matrix3d quat_to_rotation(const Eigen::Vector4d& qn);

/// Covariance factor of one Gaussian with the intermediates its VJP reuses.
struct Covariance {
  Eigen::Vector4d qn;     ///< normalised quaternion
  double q_norm = 1.0;    ///< norm of the stored quaternion
  Eigen::Matrix3d R;      ///< rotation of qn
  Eigen::Vector3d scale;  ///< exp(log_scale)
  Eigen::Matrix3d M;      ///< R S, Sigma = M M^T
};

Covariance covariance(const float* quat,        // [4] (w, x, y, z), any non-zero norm
                      const float* log_scale);  // [3]

/// VJP of covariance(): v_M is the matrix gradient dL/dM_ij. Writes dL/dquat (w.r.t. the
/// unnormalised quaternion) and dL/dlog_scale.
void covariance_vjp(const Covariance& cov, const Eigen::Matrix3d& v_M,
                    float* v_quat,        // [4] output
                    float* v_log_scale);  // [3] output

}  // namespace splatmap::raster
