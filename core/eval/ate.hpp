#pragma once
// Absolute trajectory error (ATE), as `evo_ape tum REF EST -a --t_max_diff 0.02` computes it:
// associate by timestamp, Umeyama-align the estimated positions onto the reference positions,
// then take the translation error |p_ref - (s R p_est + t)| of every associated pair.

#include "core/common/status.hpp"
#include "core/eval/alignment.hpp"
#include "core/eval/error_stats.hpp"
#include "core/trajectory/trajectory.hpp"

namespace splatmap {

struct AteConfig {
  double max_diff_s = 0.02;  ///< largest |t_ref - t_est| of an associated pair, seconds (>= 0)
  bool align = true;         ///< Umeyama-align the estimate onto the reference first
  bool with_scale = false;   ///< Sim(3) alignment (also estimates scale); needs align
};

struct AteResult {
  ErrorStats error_m;       ///< translation errors after alignment, metres
  Sim3Transform T_ref_est;  ///< the alignment applied (identity without align)
};

/// Fails for a bad config, fewer than 3 associated pairs, or degenerate alignment.
Result<AteResult> compute_ate(const Trajectory& reference, const Trajectory& estimate,
                              const AteConfig& config = {});

}  // namespace splatmap
