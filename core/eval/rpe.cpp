#include "core/eval/rpe.hpp"

#include <algorithm>
#include <numbers>
#include <string>
#include <vector>

#include "core/eval/association.hpp"

namespace splatmap {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

Status validate(const RpeConfig& config) {
  if (!(config.delta_s > 0.0)) {
    return Error{ErrorCode::kInvalidArgument,
                 "delta_s must be > 0, got " + std::to_string(config.delta_s)};
  }
  if (!(config.max_diff_s >= 0.0)) {
    return Error{ErrorCode::kInvalidArgument,
                 "max_diff_s must be >= 0, got " + std::to_string(config.max_diff_s)};
  }
  return std::nullopt;
}

}  // namespace

Result<RpeResult> compute_rpe(const Trajectory& reference, const Trajectory& estimate,
                              const RpeConfig& config) {
  if (Status bad = validate(config)) return *bad;
  std::vector<AssociatedPair> pairs = associate_by_time(reference, estimate, config.max_diff_s);
  std::stable_sort(pairs.begin(), pairs.end(),
                   [&](const AssociatedPair& a, const AssociatedPair& b) {
                     return reference[a.ref_index].t_s < reference[b.ref_index].t_s;
                   });
  std::vector<double> t_ref_s(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) t_ref_s[i] = reference[pairs[i].ref_index].t_s;

  std::vector<double> trans_m;
  std::vector<double> rot_deg;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto it = std::lower_bound(t_ref_s.begin(), t_ref_s.end(), t_ref_s[i] + config.delta_s);
    if (it == t_ref_s.end()) break;  // later i have later stamps: no partner for them either
    const size_t j = static_cast<size_t>(it - t_ref_s.begin());
    const SE3& G_i = reference[pairs[i].ref_index].T_w_c;
    const SE3& G_j = reference[pairs[j].ref_index].T_w_c;
    const SE3& P_i = estimate[pairs[i].est_index].T_w_c;
    const SE3& P_j = estimate[pairs[j].est_index].T_w_c;
    const SE3 E = (G_i.inverse() * G_j).inverse() * (P_i.inverse() * P_j);
    trans_m.push_back(E.translation().norm());
    rot_deg.push_back(E.angle() * kDegPerRad);
  }
  if (trans_m.empty()) {
    return Error{ErrorCode::kInvalidArgument, "no two of the " + std::to_string(pairs.size()) +
                                                  " associated poses are " +
                                                  std::to_string(config.delta_s) + " s apart"};
  }
  RpeResult result;
  result.translation_m = compute_error_stats(std::move(trans_m));
  result.rotation_deg = compute_error_stats(std::move(rot_deg));
  return result;
}

}  // namespace splatmap
