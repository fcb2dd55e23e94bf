#pragma once
// Umeyama (1991) least-squares alignment of two point sets: finds R, t (and optionally a scale s)
// minimising sum_i |p_ref_i - (s R p_est_i + t)|^2, with det(R) = +1 (a reflection is never
// returned). Same algorithm and conventions as evo's geometry.umeyama_alignment.

#include <Eigen/Core>

#include "core/common/status.hpp"

namespace splatmap {

/// Similarity transform p_ref = scale * R_ref_est * p_est + t_ref_est.
struct Sim3Transform {
  Eigen::Matrix3d R_ref_est = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_ref_est = Eigen::Vector3d::Zero();  ///< same unit as the reference points
  double scale = 1.0;                                   ///< 1 for an SE(3) alignment

  Eigen::Vector3d operator*(const Eigen::Vector3d& p_est) const {
    return scale * (R_ref_est * p_est) + t_ref_est;
  }
};

/// Aligns p_est onto p_ref (same number of columns, paired by column). SE(3) when with_scale is
/// false, Sim(3) otherwise. Fails for fewer than 3 points or when the points are degenerate
/// (all coincident or collinear: the cross-covariance has rank < 2).
Result<Sim3Transform> umeyama_alignment(const Eigen::Matrix3Xd& p_est,  // [3, N]
                                        const Eigen::Matrix3Xd& p_ref,  // [3, N]
                                        bool with_scale);

}  // namespace splatmap
