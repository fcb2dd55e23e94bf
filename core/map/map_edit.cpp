#include "core/map/map_edit.hpp"

#include <cmath>
#include <string>

namespace splatmap {

Status validate_map_edit(const MapEdit& edit, const GaussianMap& map) {
  const auto bad = [](const std::string& what) {
    return Error{ErrorCode::kInvalidArgument, "map edit: " + what};
  };
  if (edit.keep.size() != map.size()) return bad("keep mask size != map size");
  if (edit.added.sh_degree() != map.sh_degree()) return bad("added Gaussians' SH degree differs");
  if (edit.group_offsets.size() != edit.added.size() + 1 || edit.group_offsets.front() != 0 ||
      edit.group_offsets.back() != edit.group_members.size() ||
      edit.group_weights.size() != edit.group_members.size()) {
    return bad("group offsets, members and weights do not agree");
  }
  for (size_t g = 0; g + 1 < edit.group_offsets.size(); ++g) {
    if (edit.group_offsets[g + 1] < edit.group_offsets[g]) return bad("group offsets decrease");
    double sum = 0.0;
    for (uint32_t e = edit.group_offsets[g]; e < edit.group_offsets[g + 1]; ++e) {
      const uint32_t i = edit.group_members[e];
      if (i >= map.size() || edit.keep[i] != 0) return bad("group member out of range or kept");
      sum += edit.group_weights[e];
    }
    if (edit.group_offsets[g + 1] > edit.group_offsets[g] && std::abs(sum - 1.0) > 1e-3) {
      return bad("group weights do not sum to 1");
    }
  }
  return edit.added.validate();
}

std::vector<int32_t> apply_map_edit(const MapEdit& edit, GaussianMap& map) {
  SPLATMAP_CHECK(!validate_map_edit(edit, map).has_value(), "apply_map_edit: invalid edit");
  std::vector<int32_t> remap = map.compact(edit.keep);
  map.append(edit.added);
  return remap;
}

}  // namespace splatmap
