#pragma once
// Relative pose error (RPE) per time interval, after Sturm et al. 2012 (TUM RGB-D benchmark,
// evaluate_rpe.py with a fixed delta in seconds). On the timestamp-associated pairs, sorted by
// reference time, pose i is paired with the FIRST associated pose j whose reference stamp is
// >= t_i + delta_s (so every interval is at least delta_s long; evaluate_rpe.py takes the nearest
// stamp instead). The error is E = (G_i^-1 G_j)^-1 (P_i^-1 P_j) for reference G and estimate P
// (the paper's definition, as in evo_rpe); no alignment is needed as E ignores a global transform.

#include "core/common/status.hpp"
#include "core/eval/error_stats.hpp"
#include "core/trajectory/trajectory.hpp"

namespace splatmap {

struct RpeConfig {
  double delta_s = 1.0;      ///< time between the two poses of a pair, seconds (> 0)
  double max_diff_s = 0.02;  ///< largest |t_ref - t_est| of an associated pair, seconds (>= 0)
};

struct RpeResult {
  ErrorStats translation_m;  ///< |translation of E|, metres per delta_s
  ErrorStats rotation_deg;   ///< rotation angle of E, degrees per delta_s
};

/// Fails for a bad config or when no two associated poses are delta_s apart.
Result<RpeResult> compute_rpe(const Trajectory& reference, const Trajectory& estimate,
                              const RpeConfig& config = {});

}  // namespace splatmap
