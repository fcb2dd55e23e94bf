#include "core/eval/alignment.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <string>

namespace splatmap {
namespace {

// Fewest point pairs that determine a rigid transform.
constexpr Eigen::Index kMinPoints = 3;
// The second singular value of the cross-covariance must exceed this fraction of the first,
// otherwise the rotation is not determined (evo requires rank >= 2, with an absolute epsilon).
constexpr double kRankTolerance = 1e-12;

}  // namespace

Result<Sim3Transform> umeyama_alignment(const Eigen::Matrix3Xd& p_est,
                                        const Eigen::Matrix3Xd& p_ref, bool with_scale) {
  SPLATMAP_CHECK(p_est.cols() == p_ref.cols(), "umeyama_alignment: point counts differ");
  const Eigen::Index n = p_est.cols();
  if (n < kMinPoints) {
    return Error{ErrorCode::kInvalidArgument,
                 "alignment needs at least 3 point pairs, got " + std::to_string(n)};
  }
  const Eigen::Vector3d mean_est = p_est.rowwise().mean();
  const Eigen::Vector3d mean_ref = p_ref.rowwise().mean();
  const Eigen::Matrix3Xd x = p_est.colwise() - mean_est;
  const Eigen::Matrix3Xd y = p_ref.colwise() - mean_ref;
  const double inv_n = 1.0 / static_cast<double>(n);
  const double sigma_sq_est = x.squaredNorm() * inv_n;    // Umeyama Eq. 36
  const Eigen::Matrix3d cov = y * x.transpose() * inv_n;  // Umeyama Eq. 38

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (!(d(1) > kRankTolerance * d(0))) {
    return Error{ErrorCode::kInvalidArgument,
                 "alignment is degenerate: the points are coincident or collinear"};
  }
  Eigen::Vector3d s = Eigen::Vector3d::Ones();  // Umeyama Eq. 39: S = diag(1, 1, -1) on reflection
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;

  Sim3Transform T;
  T.R_ref_est = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();  // Eq. 40
  T.scale = with_scale ? d.dot(s) / sigma_sq_est : 1.0;                      // Eq. 42
  T.t_ref_est = mean_ref - T.scale * T.R_ref_est * mean_est;                 // Eq. 41
  return T;
}

}  // namespace splatmap
