#pragma once
// Merging a group of Gaussians into one ("super-Gaussian", MASC Sec. 3.5).
//   weights   w_i = alpha_i / sum_j alpha_j                                  (MASC, before Eq. 10)
//   mean      mu = sum w_i mu_i;  colour c = sum w_i c_i                               (Eq. 11)
//   covariance, one of:
//   - the Bures-Wasserstein barycenter (Eq. 9), by the fixed point of Alvarez-Esteban et al.
//     (2016): S <- S^-1/2 (sum w_i (S^1/2 Sigma_i S^1/2)^1/2)^2 S^-1/2. MASC's Eq. 10 squares
//     each term inside the sum instead ((S^1/2 Sigma_i S^1/2)^2): for commuting inputs that
//     map is S <- S sum w_i Sigma_i^2, not even in covariance units, which shrinks S to 0 or
//     blows it up instead of converging (tested), so the correct iteration is implemented.
//   - moment matching: the mixture's second moment sum w_i (Sigma_i + d_i d_i^T), d_i = mu_i - mu.
//     The barycenter ignores the spread of the means, so it does not keep this second moment
//     (MASC says it does): two equal discs side by side merge into one disc of the same size.
//   opacity: chosen so the rendered mass is kept: the coverage 1 - prod(1 - alpha_i G_i(x)) of
//     the group seen along the merged Gaussian's thinnest axis, integrated over the plane of its
//     two largest axes, equals alpha times the integral of the merged Gaussian's footprint.
//     Where that alpha would exceed the maximum opacity (opaque members side by side: their
//     union is flatter than one Gaussian), the opacity stays at the maximum and both in-plane
//     variances grow by the missing factor, so the mass is still kept.

#include <Eigen/Core>
#include <cstdint>
#include <span>

namespace splatmap {

enum class MergeCovariance : uint8_t { kBarycenter, kMomentMatch };

/// One member of a group, as the merge needs it.
struct MergeInput {
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  double opacity = 0.0;  ///< in (0, 1)
};

/// Bures-Wasserstein barycenter of zero-mean Gaussians with covariances `covs` and weights `w`
/// (sum 1), by the fixed point above from the weighted mean covariance; stops when the relative
/// change (Frobenius) is below `tolerance` or after `max_iterations`.
Eigen::Matrix3d bures_barycenter(std::span<const Eigen::Matrix3d> covs, std::span<const double> w,
                                 int max_iterations = 50, double tolerance = 1e-10);

/// Squared 2-Wasserstein distance between N(0, a) and N(0, b):
/// tr a + tr b - 2 tr (a^1/2 b a^1/2)^1/2.
double bures_distance2(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

/// sum w_i (Sigma_i + d_i d_i^T), d_i = mu_i - mean: the mixture's covariance about `mean`.
Eigen::Matrix3d mixture_covariance(std::span<const MergeInput> members, std::span<const double> w,
                                   const Eigen::Vector3d& mean);

/// Square root of a symmetric positive semi-definite matrix (negative eigenvalues clamped to 0).
Eigen::Matrix3d sqrtm_psd(const Eigen::Matrix3d& a);

/// Opacity of one Gaussian N(mean, cov) whose rendered mass equals the group's (header comment),
/// clamped to [min_opacity, max_opacity]. If `cov` is given and the opacity saturates, its
/// in-plane variances grow so the mass is kept (header comment).
double mass_preserving_opacity(std::span<const MergeInput> members, const Eigen::Vector3d& mean,
                               const Eigen::Matrix3d& cov, double min_opacity, double max_opacity,
                               Eigen::Matrix3d* grown_cov = nullptr);

/// Weights w_i = alpha_i / sum alpha (uniform when all opacities are 0) into `w` (size = members).
void merge_weights(std::span<const MergeInput> members, std::span<double> w);

}  // namespace splatmap
