#pragma once
// A 3D covariance back to the map's parameters: Sigma = R diag(s)^2 R^T -> (log s, quaternion).
// Used by seeding (surfels built as covariances) and by compaction (merged covariances).

#include <Eigen/Core>

namespace splatmap {

/// Smallest std-dev a factored covariance gets, metres: eigenvalues below its square (zero or
/// slightly negative from rounding) are clamped to it, so log_scale stays finite.
inline constexpr double kMinCovarianceStdM = 1e-6;

struct ScaleRotation {
  Eigen::Vector3f log_scale;  ///< natural log of the std-devs along R's columns
  Eigen::Vector4f quat;       ///< unit rotation (w, x, y, z) with R = [e0 e1 e2], det +1
};

/// Factors a symmetric covariance (only its lower triangle is read). Degenerate and isotropic
/// inputs give any valid rotation; the result always reproduces Sigma up to the clamp.
ScaleRotation factor_covariance(const Eigen::Matrix3d& sigma);

/// Sigma = R diag(exp(log_scale))^2 R^T of stored parameters (quaternion of any non-zero norm).
Eigen::Matrix3d covariance_of(const Eigen::Vector3f& log_scale, const Eigen::Vector4f& quat);

}  // namespace splatmap
