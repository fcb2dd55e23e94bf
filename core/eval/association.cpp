#include "core/eval/association.hpp"

#include <algorithm>
#include <cmath>

namespace splatmap {
namespace {

// First index of the smallest |t - t_s| by a linear scan (numpy argmin); for unsorted input.
size_t nearest_index_linear(const Trajectory& poses, double t_s) {
  size_t best = 0;
  for (size_t k = 1; k < poses.size(); ++k) {
    if (std::abs(poses[k].t_s - t_s) < std::abs(poses[best].t_s - t_s)) best = k;
  }
  return best;
}

// Same result as nearest_index_linear for a trajectory sorted by time, by binary search.
size_t nearest_index_sorted(const Trajectory& sorted, double t_s) {
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), t_s,
                                   [](const StampedPose& p, double t) { return p.t_s < t; });
  size_t k = static_cast<size_t>(it - sorted.begin());
  if (k == sorted.size()) {
    k = sorted.size() - 1;
  } else if (k > 0 && t_s - sorted[k - 1].t_s <= sorted[k].t_s - t_s) {
    k = k - 1;  // the earlier stamp is as near or nearer: argmin takes the first
  }
  while (k > 0 && sorted[k - 1].t_s == sorted[k].t_s) --k;  // first of equal stamps
  return k;
}

}  // namespace

std::vector<AssociatedPair> associate_by_time(const Trajectory& reference,
                                              const Trajectory& estimate, double max_diff_s) {
  const bool est_longer = estimate.size() > reference.size();
  const Trajectory& shorter = est_longer ? reference : estimate;
  const Trajectory& longer = est_longer ? estimate : reference;
  const bool sorted =
      std::is_sorted(longer.begin(), longer.end(),
                     [](const StampedPose& a, const StampedPose& b) { return a.t_s < b.t_s; });
  std::vector<AssociatedPair> pairs;
  for (size_t i = 0; i < shorter.size(); ++i) {
    const double t_s = shorter[i].t_s;
    const size_t k = sorted ? nearest_index_sorted(longer, t_s) : nearest_index_linear(longer, t_s);
    if (std::abs(longer[k].t_s - t_s) > max_diff_s) continue;
    pairs.push_back(est_longer ? AssociatedPair{i, k} : AssociatedPair{k, i});
  }
  return pairs;
}

}  // namespace splatmap
