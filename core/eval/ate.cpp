#include "core/eval/ate.hpp"

#include <string>
#include <vector>

#include "core/eval/association.hpp"

namespace splatmap {
namespace {

// Fewest associated pairs for an ATE (Umeyama needs 3 non-collinear points).
constexpr size_t kMinAtePairs = 3;

}  // namespace

Result<AteResult> compute_ate(const Trajectory& reference, const Trajectory& estimate,
                              const AteConfig& config) {
  if (!(config.max_diff_s >= 0.0)) {
    return Error{ErrorCode::kInvalidArgument,
                 "max_diff_s must be >= 0, got " + std::to_string(config.max_diff_s)};
  }
  if (config.with_scale && !config.align) {
    return Error{ErrorCode::kInvalidArgument, "with_scale needs align"};
  }
  const std::vector<AssociatedPair> pairs =
      associate_by_time(reference, estimate, config.max_diff_s);
  if (pairs.size() < kMinAtePairs) {
    return Error{ErrorCode::kInvalidArgument,
                 "only " + std::to_string(pairs.size()) + " poses associated within " +
                     std::to_string(config.max_diff_s) + " s (need at least 3)"};
  }
  const Eigen::Index n = static_cast<Eigen::Index>(pairs.size());
  Eigen::Matrix3Xd p_ref(3, n);  // [3, N]
  Eigen::Matrix3Xd p_est(3, n);  // [3, N]
  for (Eigen::Index i = 0; i < n; ++i) {
    p_ref.col(i) = reference[pairs[i].ref_index].T_w_c.translation();
    p_est.col(i) = estimate[pairs[i].est_index].T_w_c.translation();
  }
  AteResult result;
  if (config.align) {
    Result<Sim3Transform> T = umeyama_alignment(p_est, p_ref, config.with_scale);
    if (!T) return T.error();
    result.T_ref_est = *T;
  }
  std::vector<double> errors_m(pairs.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    errors_m[i] = (p_ref.col(i) - result.T_ref_est * Eigen::Vector3d(p_est.col(i))).norm();
  }
  result.error_m = compute_error_stats(std::move(errors_m));
  return result;
}

}  // namespace splatmap
