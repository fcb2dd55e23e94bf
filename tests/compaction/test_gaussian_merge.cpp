// Merging Gaussians (core/compaction/gaussian_merge.hpp) against the definitions: the
// Bures-Wasserstein barycenter minimises the weighted squared W2 distance and satisfies its
// fixed-point equation (MASC's printed Eq. 10 does not give it); moment matching equals the
// mixture's sampled covariance; the merged opacity keeps the rendered mass.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <vector>

#include "core/compaction/gaussian_merge.hpp"
#include "core/map/covariance_factor.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {
namespace {

Eigen::Matrix3d random_spd(std::mt19937& rng, double min_std = 0.002, double max_std = 0.02) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), s(std::log(min_std), std::log(max_std));
  const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
  const Eigen::Vector3d sd(std::exp(s(rng)), std::exp(s(rng)), std::exp(s(rng)));
  return q.toRotationMatrix() * sd.array().square().matrix().asDiagonal() *
         q.toRotationMatrix().transpose();
}

double objective(const Eigen::Matrix3d& s, const std::vector<Eigen::Matrix3d>& covs,
                 const std::vector<double>& w) {
  double total = 0.0;
  for (size_t i = 0; i < covs.size(); ++i) total += w[i] * bures_distance2(s, covs[i]);
  return total;
}

TEST(BuresBarycenter, CommutingCovariancesGiveTheMeanOfTheSquareRoots) {
  const std::vector<Eigen::Matrix3d> covs = {Eigen::Vector3d(1e-4, 4e-4, 9e-6).asDiagonal(),
                                             Eigen::Vector3d(9e-4, 1e-4, 1e-6).asDiagonal()};
  const std::vector<double> w = {0.25, 0.75};
  const Eigen::Matrix3d s = bures_barycenter(covs, w);
  const Eigen::Vector3d expected_sd =
      0.25 * Eigen::Vector3d(1e-2, 2e-2, 3e-3) + 0.75 * Eigen::Vector3d(3e-2, 1e-2, 1e-3);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::sqrt(s(k, k)), expected_sd[k], 1e-9);
}

TEST(BuresBarycenter, SatisfiesItsFixedPointAndMinimisesTheWeightedDistance) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Matrix3d> covs;
    std::vector<double> w;
    double total = 0.0;
    for (int i = 0; i < 2 + trial % 5; ++i) {
      covs.push_back(random_spd(rng));
      w.push_back(0.2 + (rng() % 100) / 100.0);
      total += w.back();
    }
    for (double& x : w) x /= total;
    const Eigen::Matrix3d s = bures_barycenter(covs, w);
    // Fixed point: S = sum w_i (S^1/2 Sigma_i S^1/2)^1/2.
    const Eigen::Matrix3d r = sqrtm_psd(s);
    Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < covs.size(); ++i) t += w[i] * sqrtm_psd(r * covs[i] * r);
    EXPECT_LT((t - s).norm(), 1e-8 * s.norm()) << "trial " << trial;
    // A minimum: every small symmetric perturbation, and the arithmetic mean, cost more.
    const double best = objective(s, covs, w);
    Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < covs.size(); ++i) mean += w[i] * covs[i];
    EXPECT_GE(objective(mean, covs, w), best - 1e-15);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int p = 0; p < 10; ++p) {
      Eigen::Matrix3d e;
      for (int k = 0; k < 9; ++k) e(k / 3, k % 3) = n(rng);
      e = 0.5 * (e + e.transpose()) * 0.01 * s.norm();
      EXPECT_GE(objective(s + e, covs, w), best - 1e-15) << "trial " << trial;
    }
  }
}

TEST(BuresBarycenter, MascEquation10AsPrintedDoesNotGiveTheBarycenter) {
  // Eq. 10 squares inside the sum: S <- S^-1/2 (sum w_i (S^1/2 Sigma_i S^1/2)^2) S^-1/2. For
  // commuting inputs that is S <- S sum w_i Sigma_i^2: not even in the units of a covariance,
  // it shrinks S geometrically (or blows it up) instead of converging to the barycenter.
  const std::vector<Eigen::Matrix3d> covs = {Eigen::Vector3d(1e-4, 1e-4, 1e-4).asDiagonal(),
                                             Eigen::Vector3d(9e-4, 9e-4, 9e-4).asDiagonal()};
  const std::vector<double> w = {0.5, 0.5};
  const Eigen::Matrix3d correct = bures_barycenter(covs, w);
  Eigen::Matrix3d s = 0.5 * (covs[0] + covs[1]);
  for (int it = 0; it < 5; ++it) {
    const Eigen::Matrix3d r = sqrtm_psd(s), r_inv = r.inverse();
    Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < covs.size(); ++i) {
      const Eigen::Matrix3d m = r * covs[i] * r;
      t += w[i] * m * m;
    }
    s = r_inv * t * r_inv;
  }
  EXPECT_NEAR(std::sqrt(correct(0, 0)), 0.02, 1e-9);  // (0.01 + 0.03) / 2
  EXPECT_LT(s.norm(), 1e-6 * correct.norm());         // collapsed towards 0
  EXPECT_LT(objective(correct, covs, w), objective(s, covs, w));
}

TEST(MomentMatch, EqualsTheSampledCovarianceOfTheMixture) {
  std::mt19937 rng(5);
  std::vector<MergeInput> members;
  for (int i = 0; i < 4; ++i) {
    std::uniform_real_distribution<double> u(-0.02, 0.02);
    members.push_back({Eigen::Vector3d(u(rng), u(rng), u(rng)), random_spd(rng), 0.3 + 0.15 * i});
  }
  std::vector<double> w(members.size());
  merge_weights(members, w);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < members.size(); ++i) mean += w[i] * members[i].mean;
  const Eigen::Matrix3d analytic = mixture_covariance(members, w, mean);
  // Sample the mixture: component i with probability w_i.
  std::discrete_distribution<int> pick(w.begin(), w.end());
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Matrix3d> chol;
  for (const MergeInput& m : members) chol.push_back(m.cov.llt().matrixL());
  constexpr int kSamples = 400000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum2 = Eigen::Matrix3d::Zero();
  for (int s = 0; s < kSamples; ++s) {
    const int i = pick(rng);
    const Eigen::Vector3d x = members[i].mean + chol[i] * Eigen::Vector3d(n(rng), n(rng), n(rng));
    sum += x;
    sum2 += x * x.transpose();
  }
  const Eigen::Vector3d m = sum / kSamples;
  const Eigen::Matrix3d sampled = sum2 / kSamples - m * m.transpose();
  EXPECT_LT((m - mean).norm(), 2e-4);
  EXPECT_LT((sampled - analytic).norm(), 0.02 * analytic.norm());
}

TEST(MomentMatch, TheBarycenterDoesNotKeepTheSecondMoment) {
  // Two equal discs side by side: the barycenter is the same disc, moment matching spans both.
  const Eigen::Matrix3d disc = Eigen::Vector3d(1e-4, 1e-4, 1e-6).asDiagonal();
  const std::vector<MergeInput> members = {{Eigen::Vector3d(-0.02, 0, 0), disc, 0.9},
                                           {Eigen::Vector3d(0.02, 0, 0), disc, 0.9}};
  const std::vector<Eigen::Matrix3d> covs = {disc, disc};
  const std::vector<double> w = {0.5, 0.5};
  EXPECT_LT((bures_barycenter(covs, w) - disc).norm(), 1e-12);
  const Eigen::Matrix3d mm = mixture_covariance(members, w, Eigen::Vector3d::Zero());
  EXPECT_NEAR(mm(0, 0), 1e-4 + 4e-4, 1e-12);
  EXPECT_NEAR(mm(1, 1), 1e-4, 1e-12);
}

/// Sum of the rendered opacity of `map` seen frontally from 1 m (the rendered mass).
double rendered_mass(const GaussianMap& map) {
  raster::Rasterizer raster(raster::RasterConfig{});
  PinholeCamera cam;
  cam.fx = cam.fy = 400.0;
  cam.cx = cam.cy = 99.5;
  cam.width = cam.height = 200;
  const SE3 T_c_w(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1.0));  // camera at z=-1
  const raster::RenderOutput& out =
      raster.forward(map, raster::RenderView{cam, T_c_w, Eigen::Vector3f::Zero()});
  double total = 0.0;
  for (float a : out.alpha) total += a;
  return total;
}

void add(GaussianMap& map, const Eigen::Vector3d& mean, const Eigen::Matrix3d& cov, double alpha) {
  GaussianParams p;
  p.mean = mean.cast<float>();
  const ScaleRotation sr = factor_covariance(cov);
  p.log_scale = sr.log_scale;
  p.quat = sr.quat;
  p.opacity_logit = logit(static_cast<float>(alpha));
  map.push_back(p);
}

TEST(MergedOpacity, KeepsTheRenderedMass) {
  // 1 cm discs, 4 px std-dev on the image: the rasterizer's low-pass filter barely matters.
  const Eigen::Matrix3d disc = Eigen::Vector3d(1e-4, 1e-4, 1e-6).asDiagonal();
  struct Case {
    double offset_m;  // half the distance between the two discs, along x
    double alpha;
  };
  // The last two saturate (opaque discs side by side): the footprint grows instead.
  for (const Case c :
       {Case{0.0, 0.5}, Case{0.01, 0.6}, Case{0.02, 0.3}, Case{0.005, 0.9}, Case{0.01, 0.95}}) {
    const std::vector<MergeInput> members = {{Eigen::Vector3d(-c.offset_m, 0, 0), disc, c.alpha},
                                             {Eigen::Vector3d(c.offset_m, 0, 0), disc, c.alpha}};
    std::vector<double> w(2);
    merge_weights(members, w);
    const Eigen::Matrix3d cov = mixture_covariance(members, w, Eigen::Vector3d::Zero());
    Eigen::Matrix3d grown;
    const double alpha =
        mass_preserving_opacity(members, Eigen::Vector3d::Zero(), cov, 0.01, 0.99, &grown);
    GaussianMap before, after;
    for (const MergeInput& m : members) add(before, m.mean, m.cov, m.opacity);
    add(after, Eigen::Vector3d::Zero(), grown, alpha);
    const double mb = rendered_mass(before), ma = rendered_mass(after);
    EXPECT_NEAR(ma / mb, 1.0, 0.08)
        << "offset " << c.offset_m << " alpha " << c.alpha << ": merged opacity " << alpha;
  }
}

}  // namespace
}  // namespace splatmap
