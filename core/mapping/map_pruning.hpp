#pragma once
// Gaussian deletion (GS-SLAM mapping): a Gaussian is removed when it is
//   - transparent: sigmoid(opacity_logit) < min_opacity;
//   - oversized: its largest std-dev exp(log_scale) > max_scale_m;
//   - a floater: in at least `free_space_votes` window keyframes its centre projects into the
//     image at camera depth z with z < D*_min - free_space_m, D*_min the smallest observed depth
//     in the 3x3 neighbourhood of that pixel (all nine valid and unmasked, else no vote; the
//     neighbourhood keeps Gaussians on a depth edge from voting against the background).
//     The vote count needed is min(free_space_votes, window size).

#include <cstdint>
#include <deque>
#include <vector>

#include "core/common/executor.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/mapping/keyframe.hpp"

namespace splatmap {

struct PruneThresholds {
  float min_opacity = 0.05f;   ///< more transparent Gaussians are removed
  float max_scale_m = 0.15f;   ///< Gaussians with a larger std-dev are removed, metres
  float free_space_m = 0.05f;  ///< floater margin in front of the observed surface, metres
  int free_space_votes = 2;    ///< keyframes that must see the Gaussian in free space (>= 1)
  float near_m = 0.01f;        ///< centres nearer to a camera than this do not vote, metres
};

struct PruneCounts {
  int64_t transparent = 0;
  int64_t oversized = 0;
  int64_t floaters = 0;  ///< counted only among Gaussians neither transparent nor oversized
  int64_t total() const { return transparent + oversized + floaters; }
};

/// Fills keep [N] (1 = keep) for `map` against the keyframes of `window`. `votes` is scratch
/// ([N], reused). Loops run on `ex`.
PruneCounts mark_prunable(const GaussianMap& map, const std::deque<Keyframe>& window,
                          const PruneThresholds& thresholds, Executor& ex,
                          std::vector<uint8_t>& keep, std::vector<uint32_t>& votes);

}  // namespace splatmap
