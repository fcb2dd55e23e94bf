#pragma once
// Stage 1 of the rasterizer: 3D covariance from the stored Gaussian parameters, and its VJP.
//   Sigma = R S S^T R^T, S = diag(exp(log_scale)), R from the normalised quaternion (w, x, y, z).

#include <Eigen/Core>

namespace splatmap::raster {

/// Rotation matrix of the unit quaternion qn = (w, x, y, z).
Eigen::Matrix3d quat_to_rotation(const Eigen::Vector4d& qn);

/// Sigma of one Gaussian with the intermediates its VJP reuses.
struct Covariance {
  Eigen::Vector4d qn;     ///< normalised quaternion
  double q_norm = 1.0;    ///< norm of the stored quaternion
  Eigen::Matrix3d R;      ///< rotation of qn
  Eigen::Vector3d scale;  ///< exp(log_scale)
  Eigen::Matrix3d Sigma;  ///< R S S^T R^T
};

Covariance covariance(const float* quat,        // [4] (w, x, y, z), any non-zero norm
                      const float* log_scale);  // [3]

/// VJP of covariance(): v_Sigma is the matrix gradient (dL = sum_ij v_Sigma_ij dSigma_ij,
/// symmetric). Writes dL/dquat (w.r.t. the unnormalised quaternion) and dL/dlog_scale.
void covariance_vjp(const Covariance& cov, const Eigen::Matrix3d& v_Sigma,
                    float* v_quat,        // [4] output
                    float* v_log_scale);  // [3] output

}  // namespace splatmap::raster
