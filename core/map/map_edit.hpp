#pragma once
// A general edit of the Gaussian map (compaction): delete, merge many-to-one into new Gaussians
// with new parameters, append. The kept Gaussians stay in order and unchanged; each appended
// Gaussian lists the old Gaussians it replaces (its group) with their merge weights, so the
// optimiser state can follow (GaussianAdam::apply_edit) and statistics are merged by the planner.

#include <cstdint>
#include <vector>

#include "core/map/gaussian_map.hpp"

namespace splatmap {

struct MapEdit {
  std::vector<uint8_t> keep;  ///< [N] 1 = the Gaussian stays as it is; 0 = deleted or merged
  GaussianMap added;          ///< new Gaussians (statistics included), appended after the kept
  /// [added.size() + 1]: the group of added Gaussian g is group_members[offsets[g], offsets[g+1])
  std::vector<uint32_t> group_offsets{0};
  std::vector<uint32_t> group_members;  ///< old indices (each with keep = 0)
  std::vector<float> group_weights;     ///< merge weight of each member, summing to 1 per group
};

/// Checks the edit fits `map` (sizes, member indices, weights); the message names the problem.
Status validate_map_edit(const MapEdit& edit, const GaussianMap& map);

/// Applies `edit` to `map` (must validate, checked). Returns the old -> new remap of the kept
/// Gaussians (-1 for the others), as GaussianMap::compact() does; the added ones follow.
std::vector<int32_t> apply_map_edit(const MapEdit& edit, GaussianMap& map);

}  // namespace splatmap
