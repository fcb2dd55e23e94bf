#include "core/compaction/gaussian_merge.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/common/check.hpp"

namespace splatmap {
namespace {

constexpr double kMinVariance = 1e-18;    // eigenvalue floor before inverting (std-dev 1e-9 m)
constexpr int kMassGrid = 12;             // samples per axis of the mass integral
constexpr double kMassExtentSigma = 3.0;  // the integral covers +-3 std-devs of every footprint

/// a^p for symmetric a (eigenvalues floored at kMinVariance), p = +-1/2.
Eigen::Matrix3d power_psd(const Eigen::Matrix3d& a, double p) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(a);
  const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(kMinVariance).array().pow(p).matrix();
  return eig.eigenvectors() * l.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

Eigen::Matrix3d sqrtm_psd(const Eigen::Matrix3d& a) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(a);
  const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * l.asDiagonal() * eig.eigenvectors().transpose();
}

double bures_distance2(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d ra = sqrtm_psd(a);
  const Eigen::Matrix3d m = ra * b * ra;
  return a.trace() + b.trace() - 2.0 * sqrtm_psd(0.5 * (m + m.transpose())).trace();
}

Eigen::Matrix3d bures_barycenter(std::span<const Eigen::Matrix3d> covs, std::span<const double> w,
                                 int max_iterations, double tolerance) {
  SPLATMAP_CHECK(covs.size() == w.size() && !covs.empty(), "bures_barycenter: sizes");
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < covs.size(); ++i) s += w[i] * covs[i];
  if (covs.size() == 1) return covs[0];
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Matrix3d r = sqrtm_psd(s);
    const Eigen::Matrix3d r_inv = power_psd(s, -0.5);
    Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < covs.size(); ++i) {
      const Eigen::Matrix3d m = r * covs[i] * r;
      t += w[i] * sqrtm_psd(0.5 * (m + m.transpose()));
    }
    Eigen::Matrix3d next = r_inv * t * t * r_inv;
    next = 0.5 * (next + next.transpose());
    const double change = (next - s).norm() / std::max(s.norm(), kMinVariance);
    s = next;
    if (change < tolerance) break;
  }
  return s;
}

Eigen::Matrix3d mixture_covariance(std::span<const MergeInput> members, std::span<const double> w,
                                   const Eigen::Vector3d& mean) {
  SPLATMAP_CHECK(members.size() == w.size(), "mixture_covariance: sizes");
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < members.size(); ++i) {
    const Eigen::Vector3d d = members[i].mean - mean;
    s += w[i] * (members[i].cov + d * d.transpose());
  }
  return s;
}

void merge_weights(std::span<const MergeInput> members, std::span<double> w) {
  SPLATMAP_CHECK(members.size() == w.size(), "merge_weights: sizes");
  double total = 0.0;
  for (const MergeInput& m : members) total += m.opacity;
  for (size_t i = 0; i < members.size(); ++i) {
    w[i] = total > 0.0 ? members[i].opacity / total : 1.0 / static_cast<double>(members.size());
  }
}

double mass_preserving_opacity(std::span<const MergeInput> members, const Eigen::Vector3d& mean,
                               const Eigen::Matrix3d& cov, double min_opacity, double max_opacity,
                               Eigen::Matrix3d* grown_cov) {
  // The plane of the merged Gaussian's two largest axes, seen along its thinnest axis.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  Eigen::Matrix<double, 3, 2> e;
  e.col(0) = eig.eigenvectors().col(1);
  e.col(1) = eig.eigenvectors().col(2);
  // Footprints: 2-D marginals (offset o, inverse covariance) of the members and the merge.
  const size_t n = members.size();
  std::vector<Eigen::Vector2d> o(n);
  std::vector<Eigen::Matrix2d> inv(n);
  Eigen::Vector2d lo(0.0, 0.0), hi(0.0, 0.0);
  const Eigen::Matrix2d c_merged = e.transpose() * cov * e;
  const Eigen::Matrix2d inv_merged = c_merged.inverse();
  for (int k = 0; k < 2; ++k) {
    const double r = kMassExtentSigma * std::sqrt(c_merged(k, k));
    lo[k] = -r;
    hi[k] = r;
  }
  for (size_t i = 0; i < n; ++i) {
    o[i] = e.transpose() * (members[i].mean - mean);
    Eigen::Matrix2d c = e.transpose() * members[i].cov * e;
    c.diagonal().array() += kMinVariance;
    inv[i] = c.inverse();
    for (int k = 0; k < 2; ++k) {
      const double r = kMassExtentSigma * std::sqrt(c(k, k));
      lo[k] = std::min(lo[k], o[i][k] - r);
      hi[k] = std::max(hi[k], o[i][k] + r);
    }
  }
  // Midpoint rule on the same grid for both integrals (the cell area cancels).
  double group_mass = 0.0, unit_mass = 0.0;
  for (int gy = 0; gy < kMassGrid; ++gy) {
    for (int gx = 0; gx < kMassGrid; ++gx) {
      const Eigen::Vector2d x(lo[0] + (gx + 0.5) * (hi[0] - lo[0]) / kMassGrid,
                              lo[1] + (gy + 0.5) * (hi[1] - lo[1]) / kMassGrid);
      double transmit = 1.0;
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d d = x - o[i];
        transmit *= 1.0 - members[i].opacity * std::exp(-0.5 * d.dot(inv[i] * d));
      }
      group_mass += 1.0 - transmit;
      unit_mass += std::exp(-0.5 * x.dot(inv_merged * x));
    }
  }
  const double alpha = unit_mass > 0.0 ? group_mass / unit_mass : max_opacity;
  if (grown_cov != nullptr) {
    *grown_cov = cov;
    if (alpha > max_opacity) {  // the footprint's integral is proportional to the variance
      const double grow = alpha / max_opacity;  // product, so each in-plane variance x grow
      const Eigen::Vector3d l(eig.eigenvalues()[0], grow * eig.eigenvalues()[1],
                              grow * eig.eigenvalues()[2]);
      *grown_cov = eig.eigenvectors() * l.asDiagonal() * eig.eigenvectors().transpose();
    }
  }
  return std::clamp(alpha, min_opacity, max_opacity);
}

}  // namespace splatmap
