#pragma once
// Internal to core/compaction: what the compaction methods share (compaction.hpp has the
// design). compaction.cpp holds the baselines and the MapEdit; masc_grouping.cpp the MASC
// grouping.

#include <cstdint>
#include <span>
#include <vector>

#include "core/compaction/compaction.hpp"
#include "core/compaction/spectral_graph.hpp"

namespace splatmap::compaction_detail {

/// Groups of original indices; the result of every method before it becomes a MapEdit.
struct Grouping {
  std::vector<std::vector<uint32_t>> groups;  // merged into one Gaussian each (size >= 2)
  std::vector<uint32_t> removed;              // deleted outright
  int rounds = 0;
  int landmarks = 0;
};

/// A merged Gaussian in double precision, with its members' weights.
struct Merged {
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  double opacity = 0.0;
  std::vector<double> w;
};

/// Importance of Gaussian i for deletion: opacity x mean contribution (opacity alone if unseen).
double importance(const GaussianMap& map, const GaussianGeometry& g, size_t i);

/// The merge of `members` of `g` (gaussian_merge.hpp) with config.merge_covariance.
Merged merge_members(const GaussianGeometry& g, std::span<const uint32_t> members,
                     const CompactionConfig& c);

/// Appends the indices of the `count` lowest scores of `scored` (score, index) to `removed`.
void remove_lowest(std::vector<std::pair<double, uint32_t>> scored, size_t count,
                   std::vector<uint32_t>& removed);

/// MASC's grouping (compaction.hpp) of `map` down to `target` Gaussians.
Grouping group_masc(const GaussianMap& map, const GaussianGeometry& g, size_t target,
                    const CompactionConfig& c, Executor& ex);

}  // namespace splatmap::compaction_detail
