// The mapping operations on their own: Adam (remap, growth, sparsity), the loss terms and their
// gradients, the expansion skip mask and the deletion criteria.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/mapping/gaussian_adam.hpp"
#include "core/mapping/map_expansion.hpp"
#include "core/mapping/map_pruning.hpp"
#include "service/runtime/thread_pool.hpp"
#include "tests/mapping/mapping_fixtures.hpp"

namespace splatmap::test {
namespace {

GaussianMap random_map(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  GaussianMap map;
  GaussianParams g;
  for (size_t i = 0; i < n; ++i) {
    g.mean = {u(rng), u(rng), 2.0f + u(rng)};
    g.log_scale = {-4.0f + u(rng), -4.0f + u(rng), -4.0f + u(rng)};
    g.quat = Eigen::Vector4f(1.0f, 0.1f * u(rng), 0.1f * u(rng), 0.1f * u(rng)).normalized();
    g.opacity_logit = u(rng);
    g.sh_dc = {u(rng), u(rng), u(rng)};
    map.push_back(g);
  }
  return map;
}

/// Gradients for Gaussians identified by `ids` (their original index) at step `step`.
raster::RenderGradients fake_grads(const std::vector<int>& ids, int step) {
  raster::RenderGradients g;
  const size_t n = ids.size();
  g.v_means.resize(3 * n);
  g.v_log_scales.resize(3 * n);
  g.v_quats.resize(4 * n);
  g.v_opacity_logits.resize(n);
  g.v_sh_dc.resize(3 * n);
  for (size_t i = 0; i < n; ++i) {
    auto val = [&](int k) { return std::sin(0.7f * ids[i] + 1.3f * step + 0.37f * k) * 1e-4f; };
    for (int k = 0; k < 3; ++k) g.v_means[3 * i + k] = val(k);
    for (int k = 0; k < 3; ++k) g.v_log_scales[3 * i + k] = val(3 + k);
    for (int k = 0; k < 4; ++k) g.v_quats[4 * i + k] = val(6 + k);
    g.v_opacity_logits[i] = val(10);
    for (int k = 0; k < 3; ++k) g.v_sh_dc[3 * i + k] = val(11 + k);
  }
  return g;
}

constexpr AdamRates kRates{1e-3f, 1e-2f, 1e-3f, 5e-2f, 2e-2f};

TEST(GaussianAdam, RemapMatchesOptimisingTheKeptGaussiansAlone) {
  ThreadPool two(2);
  const std::vector<int> all = {0, 1, 2, 3, 4, 5};
  const std::vector<int> kept = {0, 2, 3, 5};
  GaussianMap full = random_map(all.size(), 3);
  GaussianMap alone;
  for (int i : kept) alone.push_back(full.get(static_cast<size_t>(i)));
  GaussianAdam adam_full, adam_alone;
  adam_full.resize(full.size());
  adam_alone.resize(alone.size());
  for (int step = 0; step < 3; ++step) {
    std::vector<uint8_t> active(all.size(), 1);
    if (step == 1) active[2] = 0;  // Gaussian 2 not visible in this step
    std::vector<uint8_t> active_alone = {1, static_cast<uint8_t>(step == 1 ? 0 : 1), 1, 1};
    adam_full.step(fake_grads(all, step), active, kRates, two, full);
    adam_alone.step(fake_grads(kept, step), active_alone, kRates, serial(), alone);
  }
  std::vector<uint8_t> keep = {1, 0, 1, 1, 0, 1};
  adam_full.apply_remap(full.compact(keep));
  ASSERT_EQ(adam_full.size(), kept.size());
  EXPECT_EQ(adam_full.steps(1), 2u);  // old Gaussian 2 skipped one step
  for (int step = 3; step < 5; ++step) {
    const std::vector<uint8_t> active(kept.size(), 1);
    adam_full.step(fake_grads(kept, step), active, kRates, two, full);
    adam_alone.step(fake_grads(kept, step), active, kRates, serial(), alone);
  }
  for (size_t i = 0; i < kept.size(); ++i) {
    const GaussianParams a = full.get(i), b = alone.get(i);
    EXPECT_EQ(a.mean, b.mean) << i;
    EXPECT_EQ(a.log_scale, b.log_scale) << i;
    EXPECT_EQ(a.quat, b.quat) << i;
    EXPECT_EQ(a.opacity_logit, b.opacity_logit) << i;
    EXPECT_EQ(a.sh_dc, b.sh_dc) << i;
  }
}

TEST(GaussianAdam, AppendedGaussiansStartFreshAndInactiveOnesStayPut) {
  GaussianMap map = random_map(4, 5);
  GaussianAdam adam;
  adam.resize(map.size());
  const std::vector<int> ids = {0, 1, 2, 3};
  for (int step = 0; step < 20; ++step) {
    adam.step(fake_grads(ids, step), std::vector<uint8_t>(4, 1), kRates, serial(), map);
  }
  map.push_back(random_map(1, 9).get(0));  // expansion appends a Gaussian
  adam.resize(map.size());
  const GaussianMap before = map;
  const std::vector<int> ids5 = {0, 1, 2, 3, 4};
  const raster::RenderGradients g = fake_grads(ids5, 20);
  adam.step(g, std::vector<uint8_t>{1, 0, 1, 1, 1}, kRates, serial(), map);
  EXPECT_EQ(adam.steps(4), 1u);
  EXPECT_EQ(adam.steps(1), 20u);
  // Bias-corrected first step of a fresh Gaussian: exactly -lr * sign(g).
  for (int k = 0; k < 3; ++k) {
    const float step = map.means()[12 + k] - before.means()[12 + k];
    EXPECT_NEAR(step, -kRates.means_m * std::copysign(1.0f, g.v_means[12 + k]), 1e-6f);
  }
  EXPECT_NEAR(map.opacity_logits()[4] - before.opacity_logits()[4],
              -kRates.opacity_logits * std::copysign(1.0f, g.v_opacity_logits[4]), 1e-6f);
  const GaussianParams p1 = map.get(1), q1 = before.get(1);
  EXPECT_EQ(p1.mean, q1.mean);
  EXPECT_EQ(p1.sh_dc, q1.sh_dc);
  for (size_t i = 0; i < map.size(); ++i) {
    EXPECT_NEAR(Eigen::Map<const Eigen::Vector4f>(&map.quats()[4 * i]).norm(), 1.0f, 1e-6f);
  }
}

TEST(GaussianAdam, WarmupShrinksTheFirstStepsOfMeansAndColoursOnly) {
  AdamRates rates = kRates;
  rates.warmup_steps = 4;
  GaussianMap map = random_map(1, 13);
  GaussianAdam adam;
  adam.resize(1);
  const std::vector<int> id = {0};
  // Steps t = 1 .. 5 with the same gradient: bias-corrected Adam steps exactly lr * sign(g), so
  // means and SH DC move by lr x min(1, t / 4) and the other groups by lr every step.
  const raster::RenderGradients g = fake_grads(id, 1);  // no zero component
  for (uint32_t t = 1; t <= 5; ++t) {
    const GaussianMap before = map;
    adam.step(g, std::vector<uint8_t>{1}, rates, serial(), map);
    const float warm = std::min(1.0f, static_cast<float>(t) / 4.0f);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(map.means()[k] - before.means()[k],
                  -warm * rates.means_m * std::copysign(1.0f, g.v_means[k]), 1e-6f)
          << "t " << t;
      EXPECT_NEAR(map.sh_dc()[k] - before.sh_dc()[k],
                  -warm * rates.sh_dc * std::copysign(1.0f, g.v_sh_dc[k]), 1e-5f)
          << "t " << t;
    }
    EXPECT_NEAR(map.opacity_logits()[0] - before.opacity_logits()[0],
                -rates.opacity_logits * std::copysign(1.0f, g.v_opacity_logits[0]), 1e-5f)
        << "t " << t;
  }
}

TEST(MappingLoss, IsotropyGradientMatchesFiniteDifferences) {
  GaussianMap map = random_map(5, 11);
  const std::vector<uint8_t> active = {1, 1, 0, 1, 1};
  constexpr double kWeight = 10.0;
  std::vector<float> grad(3 * map.size(), 0.0f);
  const double loss = isotropy_loss(map, active, kWeight, &grad);
  EXPECT_GT(loss, 0.0);
  constexpr float kStep = 1e-3f;  // log-scale step of the central differences
  for (size_t k = 0; k < grad.size(); ++k) {
    const float x = map.log_scales()[k];
    map.log_scales()[k] = x + kStep;
    const double lp = isotropy_loss(map, active, kWeight, nullptr);
    map.log_scales()[k] = x - kStep;
    const double lm = isotropy_loss(map, active, kWeight, nullptr);
    map.log_scales()[k] = x;
    const double fd = (lp - lm) / (2.0 * kStep);
    EXPECT_NEAR(grad[k], fd, 1e-3 * std::abs(fd) + 1e-9) << "index " << k;
  }
  EXPECT_EQ(grad[6], 0.0f);  // inactive Gaussian 2
}

TEST(MappingLoss, ImageLossWeightsMasksAndSkipsInvalidDepth) {
  // 3 pixels: normal, invalid observed depth, masked.
  ProcessedFrame f;
  f.rgb = cv::Mat(1, 3, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  f.depth_m = (cv::Mat_<float>(1, 3) << 2.0f, 0.0f, 2.0f);
  f.weight = (cv::Mat_<float>(1, 3) << 1.0f, 1.0f, 0.0f);
  raster::RenderOutput r;
  r.width = 3;
  r.height = 1;
  r.color = {0.6f, 0.4f, 0.5f, 0.7f, 0.7f, 0.7f, 0.0f, 0.0f, 0.0f};
  r.depth = {2.5f, 1.0f, 0.0f};
  r.alpha = {1.0f, 1.0f, 1.0f};
  const ImageLossWeights w{0.8f, 0.3f};
  std::vector<float> v_color(9, 9.0f), v_depth(3, 9.0f), v_alpha(3, 9.0f);
  const double loss =
      image_loss(r, f, f.weight, {}, w, v_color.data(), v_depth.data(), v_alpha.data());
  const double expected = (0.8 * (0.1 + 0.1 + 0.0) / 3.0 + 0.3 * 0.5 + 0.8 * 0.2) / 3.0;
  EXPECT_NEAR(loss, expected, 1e-6);
  EXPECT_NEAR(v_color[0], 0.8f / 3.0f / 3.0f, 1e-7f);
  EXPECT_NEAR(v_color[1], -0.8f / 3.0f / 3.0f, 1e-7f);
  EXPECT_EQ(v_color[2], 0.0f);
  EXPECT_NEAR(v_depth[0], 0.3f / 3.0f, 1e-7f);
  EXPECT_NEAR(v_alpha[0], -0.3f / 3.0f * 2.0f, 1e-7f);  // d|D - O D*|/dO = -D* sign
  EXPECT_EQ(v_depth[1], 0.0f);                          // invalid observed depth
  EXPECT_EQ(v_alpha[1], 0.0f);
  for (int k = 6; k < 9; ++k) EXPECT_EQ(v_color[k], 0.0f);  // masked
  EXPECT_EQ(v_depth[2], 0.0f);
  EXPECT_EQ(v_alpha[2], 0.0f);
}

// Partial coverage at the observed depth (D / O = D*) costs nothing: the depth term does not push
// surfaces behind the observed one to make up for O < 1.
TEST(MappingLoss, DepthTermIsZeroAtTheObservedDepthWhateverTheOpacity) {
  ProcessedFrame f;
  f.rgb = cv::Mat(1, 2, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  f.depth_m = (cv::Mat_<float>(1, 2) << 2.0f, 2.0f);
  f.weight = (cv::Mat_<float>(1, 2) << 1.0f, 1.0f);
  raster::RenderOutput r;
  r.width = 2;
  r.height = 1;
  r.color.assign(6, 0.5f);
  r.alpha = {0.6f, 0.6f};
  r.depth = {1.2f, 1.26f};  // D / O = 2.0 (right) and 2.1 (10 cm behind)
  std::vector<float> v_color(6), v_depth(2), v_alpha(2);
  const double loss = image_loss(r, f, f.weight, {}, ImageLossWeights{0.0f, 1.0f}, v_color.data(),
                                 v_depth.data(), v_alpha.data());
  EXPECT_NEAR(loss, 0.6 * 0.1 / 2.0, 1e-6);  // only the second pixel, weighted by O
  EXPECT_EQ(v_depth[0], 0.0f);
  EXPECT_EQ(v_alpha[0], 0.0f);
  EXPECT_GT(v_depth[1], 0.0f);
}

// Seeding's depth smoothing lowers per-pixel noise on a surface, keeps a 10 cm step at 2 m and
// keeps holes.
TEST(MapExpansion, SeedDepthSmoothingKeepsEdgesAndHoles) {
  cv::Mat clean(60, 80, CV_32FC1);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 80; ++x) clean.at<float>(y, x) = x < 40 ? 2.0f : 2.1f;
  }
  cv::Mat noisy = clean.clone();
  cv::RNG rng(3);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 80; ++x) noisy.at<float>(y, x) += static_cast<float>(rng.gaussian(0.006));
  }
  noisy.at<float>(30, 20) = 0.0f;
  cv::Mat out;
  smooth_depth_for_seeding(noisy, 0.005, out);
  double err_in = 0, err_out = 0;
  int n = 0;
  for (int y = 2; y < 58; ++y) {
    for (int x = 2; x < 78; ++x) {
      if (x >= 37 && x <= 42) continue;  // next to the step
      err_in += std::abs(noisy.at<float>(y, x) - clean.at<float>(y, x));
      err_out += std::abs(out.at<float>(y, x) - clean.at<float>(y, x));
      ++n;
    }
  }
  EXPECT_LT(err_out, 0.5 * err_in) << "mean error " << err_in / n << " -> " << err_out / n;
  EXPECT_EQ(out.at<float>(30, 20), 0.0f);
  for (int y = 5; y < 55; y += 7) {
    EXPECT_NEAR(out.at<float>(y, 39), 2.0f, 0.02f) << y;  // no blend across the step
    EXPECT_NEAR(out.at<float>(y, 40), 2.1f, 0.02f) << y;
  }
}

// Filtering only the seeding grid (and there only where seeding reads) gives the full filter's
// values there and leaves every other pixel at its input depth.
TEST(MapExpansion, SeedDepthSmoothingOnTheGridMatchesTheFullFilterWhereSeedingReads) {
  cv::Mat depth(41, 57, CV_32FC1);
  cv::Mat skip(depth.size(), CV_8UC1);
  cv::RNG rng(5);
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      depth.at<float>(y, x) = rng.uniform(0.0, 1.0) < 0.1
                                  ? 0.0f
                                  : (x < 30 ? 1.5f : 2.5f) + static_cast<float>(rng.gaussian(0.01));
      skip.at<uint8_t>(y, x) = rng.uniform(0.0, 1.0) < 0.9 ? 255 : 0;
    }
  }
  cv::Mat full, grid, grid_all;
  smooth_depth_for_seeding(depth, 0.005, full);
  const int stride = 2;
  smooth_depth_for_seeding(depth, 0.005, grid, stride, skip);
  smooth_depth_for_seeding(depth, 0.005, grid_all, stride, cv::Mat());
  auto seeds = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < skip.cols && y < skip.rows && skip.at<uint8_t>(y, x) == 0;
  };
  int read = 0, kept = 0;
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      const bool on_grid = x % stride == stride / 2 && y % stride == stride / 2;
      const bool read_by_seeding =
          on_grid && (seeds(x, y) || seeds(x - stride, y) || seeds(x + stride, y) ||
                      seeds(x, y - stride) || seeds(x, y + stride));
      if (read_by_seeding) {
        EXPECT_EQ(grid.at<float>(y, x), full.at<float>(y, x)) << x << "," << y;
        ++read;
      } else {
        EXPECT_EQ(grid.at<float>(y, x), depth.at<float>(y, x)) << x << "," << y;
        ++kept;
      }
      EXPECT_EQ(grid_all.at<float>(y, x), on_grid ? full.at<float>(y, x) : depth.at<float>(y, x))
          << x << "," << y;
    }
  }
  EXPECT_GT(read, 50);
  EXPECT_GT(kept, read);
}

TEST(MapExpansion, SkipMaskSeedsHolesNewSurfacesAndWrongColours) {
  // 7 pixels: hole, surface in front, wrong colour, fine, render in front, no depth, masked.
  ProcessedFrame f;
  f.rgb = cv::Mat(1, 7, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  f.depth_m = (cv::Mat_<float>(1, 7) << 2.0f, 1.5f, 2.0f, 2.0f, 3.0f, 0.0f, 2.0f);
  f.weight = (cv::Mat_<float>(1, 7) << 1, 1, 1, 1, 1, 1, 0);
  raster::RenderOutput r;
  r.width = 7;
  r.height = 1;
  r.alpha = {0.2f, 1.0f, 1.0f, 0.8f, 1.0f, 0.1f, 0.1f};
  r.depth = {0.4f, 2.0f, 2.0f, 1.6f, 2.0f, 0.0f, 0.0f};  // D; D / O = 2 where O > 0.5
  r.color.assign(21, 0.5f);
  for (int k = 0; k < 3; ++k) r.color[6 + k] = 0.0f;  // pixel 2: colour off by 0.5
  cv::Mat skip;
  const int64_t n = expansion_skip_mask(r, f, f.weight, ExpansionThresholds{}, skip);
  EXPECT_EQ(n, 3);
  const std::vector<uint8_t> expected = {0, 0, 0, 255, 255, 255, 255};
  for (int x = 0; x < 7; ++x) EXPECT_EQ(skip.at<uint8_t>(0, x), expected[x]) << "pixel " << x;
}

TEST(MapPruning, RemovesTransparentOversizedAndFloatingGaussians) {
  ThreadPool two(2);
  const Keyframe a = trajectory_keyframe(0, 0.0);
  const Keyframe b = trajectory_keyframe(1, 0.2);
  GaussianMap map = seeded_map({a.frame});
  const size_t n_surface = map.size();
  const int u = a.frame.width() / 2, v = a.frame.height() / 2;
  const double z = a.frame.depth_m.at<float>(v, u);
  GaussianParams g = map.get(0);
  g.mean = (a.T_w_c * a.frame.camera.backproject(u, v, z)).cast<float>();
  g.opacity_logit = logit(0.01f);  // transparent
  map.push_back(g);
  g.opacity_logit = logit(0.9f);
  g.log_scale.setConstant(std::log(0.3f));  // oversized
  map.push_back(g);
  g = map.get(0);
  g.mean = (a.T_w_c * a.frame.camera.backproject(u, v, 0.5 * z)).cast<float>();  // floater
  map.push_back(g);

  const PruneThresholds t;  // defaults: 0.05 opacity, 0.15 m, 0.05 m, 2 votes
  std::vector<uint8_t> keep;
  std::vector<uint32_t> votes;
  const PruneCounts c = mark_prunable(map, std::deque<Keyframe>{a, b}, t, two, keep, votes);
  EXPECT_EQ(c.transparent, 1);
  EXPECT_EQ(c.oversized, 1);
  EXPECT_EQ(keep[n_surface], 0);
  EXPECT_EQ(keep[n_surface + 1], 0);
  EXPECT_EQ(keep[n_surface + 2], 0);
  EXPECT_LE(c.floaters, 1 + static_cast<int64_t>(n_surface / 200)) << "surface Gaussians kept";

  // Seen in free space by one of two keyframes only (the other looks away): kept.
  const Keyframe away = make_keyframe(
      2, a.T_w_c * SE3(so3_exp(Eigen::Vector3d(0.0, 3.1, 0.0)), Eigen::Vector3d::Zero()));
  mark_prunable(map, std::deque<Keyframe>{a, away}, t, serial(), keep, votes);
  EXPECT_EQ(votes[n_surface + 2], 1u);
  EXPECT_EQ(keep[n_surface + 2], 1);
}

}  // namespace
}  // namespace splatmap::test
