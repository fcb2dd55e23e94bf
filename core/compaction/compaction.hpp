#pragma once
// Map compaction: plans a MapEdit that brings a map down to a target number of Gaussians.
// Methods (compaction.method):
//   masc     MASC (masc-spectral-compaction): statistical topology graph + Nystrom spectral
//            embedding (spectral_graph.hpp), then a grouping at near-linear cost in place of the
//            paper's k-means with K = rho N clusters (infeasible at N = 200k on a CPU):
//            graph-constrained agglomeration. Candidate pairs are the kNN edges whose Eq. 5
//            exponent is at most max_merge_exponent (a larger one is a geometric discontinuity
//            or a colour edge: never merged), ordered by
//              cost = (exponent + spectral_weight * |u_i - u_j|^2 / mean over edges of |u_i -
//              u_j|^2)
//                     x (1 - importance_weight + importance_weight * (I_i + I_j) / mean (I_i +
//                     I_j))
//            with I the importance (opacity x mean contribution, summed over a group): what a
//            merge changes in the render scales with how much the pair contributes to it.
//            Each round is a greedy matching in cost order (every group merges at most once, so
//            groups stay compact and grow at most 2x per round); merged groups become nodes with
//            their merged Gaussian and mean spectral coordinate, edges between them are
//            re-scored, and rounds repeat until the target is met or no pair is left. If the
//            target is still not met, the least important groups (opacity x mean contribution)
//            are deleted.
//   random   deletes Gaussians chosen uniformly at random (MASC Table 4 baseline);
//   opacity  deletes the least important Gaussians (opacity x mean contribution; never-seen
//            ones count opacity alone);
//   kmeans   Euclidean k-means on the means with K = target (random initial centres, Lloyd
//            iterations with a kd-tree over the centres), each cluster merged into one;
//   none     no compaction.
// Merging (gaussian_merge.hpp): weights alpha_i / sum alpha, mean and colour (all SH
// coefficients) weighted, covariance by merge_covariance, opacity keeping the rendered mass.
// Merged statistics: times_seen max, contribution_sum sum, max_radius_px max, created_frame min,
// depth_guessed only if every member was.

#include <cstdint>
#include <string_view>

#include "core/common/executor.hpp"
#include "core/common/status.hpp"
#include "core/compaction/gaussian_merge.hpp"
#include "core/map/map_edit.hpp"

namespace splatmap {

enum class CompactionMethod : uint8_t { kNone, kMasc, kRandom, kOpacity, kKmeans };

std::string_view compaction_method_name(CompactionMethod m);

struct CompactionConfig {
  CompactionMethod method = CompactionMethod::kMasc;  ///< masc, random, opacity, kmeans or none
  MergeCovariance merge_covariance = MergeCovariance::kMomentMatch;  ///< moments or barycenter
  int knn = 10;                     ///< neighbours per Gaussian in the topology graph (k_nn)
  double landmark_fraction = 0.02;  ///< Nystrom landmarks as a fraction of the map (m / N)
  int max_landmarks = 512;          ///< ... at most this many (>= 2)
  int anchor_neighbors = 4;         ///< landmarks each Gaussian connects to (>= 1)
  int embedding_dims = 8;           ///< spectral coordinates (1 .. 16)
  double sigma_geo = 3.0;           ///< SKL bandwidth sigma_geo (MASC Eq. 5)
  double sigma_app = 0.1;           ///< colour bandwidth sigma_app, RGB 0..1 (MASC Eq. 5)
  double spectral_weight = 1.0;     ///< weight of the spectral distance in the merge cost
  double importance_weight = 1.0;   ///< merge cost x (1 - w + w x pair importance / mean), [0, 1]
  double max_merge_exponent = 8.0;  ///< pairs with a larger Eq. 5 exponent never merge
  int max_group_size = 8;           ///< Gaussians merged into one at most (>= 2)
  int kmeans_iterations = 4;        ///< Lloyd iterations of the kmeans baseline (>= 1)
  double max_opacity = 0.99;        ///< merged opacity is clamped to this, (0, 1)
  uint32_t seed = 11;               ///< random choices (deterministic)

  /// Checks the fields; the error names the field (prefix "compaction.") and its bound.
  Status validate() const;
};

struct CompactionReport {
  int64_t input = 0;           ///< Gaussians before
  int64_t output = 0;          ///< Gaussians after
  int64_t removed = 0;         ///< Gaussians deleted outright
  int64_t merged_groups = 0;   ///< new Gaussians, each from a group of 2 or more
  int64_t merged_members = 0;  ///< Gaussians merged into them
  int rounds = 0;              ///< agglomeration rounds (masc)
  int landmarks = 0;           ///< Nystrom landmarks (masc)
};

/// Plans the edit that brings `map` to at most `target` Gaussians with config.method (nothing
/// when the map is already small enough or the method is none). Loops run on `ex`.
MapEdit plan_compaction(const GaussianMap& map, size_t target, const CompactionConfig& config,
                        Executor& ex, CompactionReport* report);

}  // namespace splatmap
