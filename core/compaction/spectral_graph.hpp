#pragma once
// The statistical topology graph of MASC (Sec. 3.2) and its Nystrom spectral embedding
// (Sec. 3.4), as a CPU daemon can afford them:
// - kNN over Gaussian means (nanoflann); edge affinity W_ij = exp(-D_SKL/sigma_geo^2 -
//   |c_i - c_j|^2 / sigma_app^2) with the symmetrised KL divergence of Eq. 4 (Eq. 5).
// - Landmarks by farthest-point sampling. MASC's Nystrom (Eq. 7) takes C = W_{.,A}, the kNN-
//   truncated affinity to the landmarks: with m << N most Gaussians have no landmark among
//   their k neighbours, so their rows of C are zero and they get no embedding at all. Instead
//   each Gaussian connects to its k nearest landmarks (an anchor graph, Liu et al. 2010), with a
//   per-row bandwidth: the exponent is divided by max(1, the row's smallest exponent), so the
//   nearest landmark always weighs at least exp(-1) and no row is degenerate.
// - The affinity is W ~ C Lambda^-1 C^T (Lambda = diag(C^T 1): the anchor-graph form of the
//   Nystrom factorisation C W_AA^+ C^T, positive semi-definite by construction). Spectral
//   clustering wants the normalised affinity D^-1/2 W D^-1/2 (MASC's Eq. 8 uses W itself);
//   the degrees come through the factors, d = C Lambda^-1 (C^T 1), never forming W. With
//   G = D^-1/2 C Lambda^-1/2 the eigenvectors of G G^T follow from the m x m matrix G^T G; the
//   embedding keeps `dims` of them after the trivial one, rows normalised (Ng-Jordan-Weiss).

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/common/executor.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap {

/// What the graph needs of each Gaussian, computed once per compaction.
struct GaussianGeometry {
  std::vector<Eigen::Vector3f> mean;     ///< [N] world frame, metres
  std::vector<Eigen::Matrix3f> cov;      ///< [N] covariance, m^2
  std::vector<Eigen::Matrix3f> cov_inv;  ///< [N] its inverse (eigenvalues floored)
  std::vector<Eigen::Vector3f> rgb;      ///< [N] DC colour, 0..1
  std::vector<float> opacity;            ///< [N] sigmoid of the logit
};

GaussianGeometry gaussian_geometry(const GaussianMap& map, Executor& ex);

/// Inverse of the covariance R diag(exp(log_scale))^2 R^T, std-devs floored (1e-8 m) first.
Eigen::Matrix3f inverse_covariance(const Eigen::Vector3f& log_scale, const Eigen::Vector4f& quat);

/// Symmetrised KL divergence of Gaussians i and j of `g` (MASC Eq. 4, d = 3).
float skl_divergence(const GaussianGeometry& g, size_t i, size_t j);

/// Bandwidths of the affinity (MASC Eq. 5).
struct AffinityBandwidth {
  float sigma_geo = 3.0f;  ///< divides D_SKL (squared)
  float sigma_app = 0.1f;  ///< divides the RGB distance (squared)
};

/// The exponent of Eq. 5: D_SKL / sigma_geo^2 + |c_i - c_j|^2 / sigma_app^2.
float affinity_exponent(const GaussianGeometry& g, size_t i, size_t j, const AffinityBandwidth& b);

/// k nearest neighbours of every mean, self excluded: neighbors[i * k + r], distance-ordered;
/// rows of a map with fewer than k + 1 Gaussians are padded with i itself.
struct KnnGraph {
  int k = 0;
  std::vector<uint32_t> neighbors;  ///< [N, k]
};
KnnGraph knn_graph(std::span<const Eigen::Vector3f> points, int k, Executor& ex);

/// Index of the nearest of `refs` for every query point (refs must not be empty).
std::vector<uint32_t> nearest_points(std::span<const Eigen::Vector3f> refs,
                                     std::span<const Eigen::Vector3f> queries, Executor& ex);

/// `m` indices by farthest-point sampling from index 0 (all indices when m >= N).
std::vector<uint32_t> farthest_point_sampling(std::span<const Eigen::Vector3f> points, size_t m);

/// Each Gaussian's k nearest landmarks and their weights (header comment).
struct AnchorGraph {
  int k = 0;
  size_t landmarks = 0;
  std::vector<uint32_t> anchor;  ///< [N, k] landmark index, 0 .. landmarks - 1
  std::vector<float> weight;     ///< [N, k] affinity, in (0, 1]
};
AnchorGraph anchor_graph(const GaussianGeometry& g, std::span<const uint32_t> landmarks, int k,
                         const AffinityBandwidth& b, Executor& ex);

/// Degrees of the Nystrom affinity, d = C Lambda^-1 (C^T 1), one per Gaussian. Since
/// Lambda = diag(C^T 1), Lambda^-1 (C^T 1) = 1 and d is C's row sums.
std::vector<double> anchor_degrees(const AnchorGraph& a);

/// Largest embedding dimension.
inline constexpr int kMaxEmbeddingDims = 16;

/// Normalised spectral embedding [N, dims] (row-major, rows of unit length), header comment.
/// dims is clamped to [0, min(kMaxEmbeddingDims, landmarks - 1)]; *dims_out gets it.
std::vector<float> spectral_embedding(const AnchorGraph& a, int dims, int* dims_out);

}  // namespace splatmap
