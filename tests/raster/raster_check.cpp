#include "tests/raster/raster_check.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "service/runtime/thread_pool.hpp"

namespace splatmap::test {
namespace {

/// Fraction of rendered pixels that may be ambiguous before a comparison is meaningless.
constexpr double kMaxAmbiguousFraction = 0.02;
/// alpha_min of the finite-difference config: the cutoff jump alpha_min * |c| is negligible.
constexpr float kFdAlphaMin = 1e-6f;

double loss(const RefOutput& r, const LossWeights& w) {
  double l = 0.0;
  for (size_t i = 0; i < r.color.size(); ++i) l += w.color[i] * r.color[i];
  for (size_t i = 0; i < r.depth.size(); ++i) {
    l += w.depth[i] * r.depth[i] + w.alpha[i] * r.alpha[i];
  }
  return l;
}

/// One parameter array of the map: its name, reference array and fast gradient.
struct Group {
  const char* name;
  std::vector<double> RefGaussians::*values;
  const std::vector<float>* fast;
  int stride;
};

struct Entry {
  std::string name;
  double fd = 0.0, fast = 0.0;
  int group = 0;
  bool valid = false;
};

/// Central difference of the reference loss; invalid if a discrete decision changes.
template <class Apply>
Entry central_difference(const Apply& apply, double eps, uint64_t base_hash) {
  Entry e;
  const auto [lp, hp] = apply(+eps);
  const auto [lm, hm] = apply(-eps);
  e.fd = (lp - lm) / (2.0 * eps);
  e.valid = hp == base_hash && hm == base_hash;
  return e;
}

constexpr int kGaussianGroups = 5;

/// Everything a reference finite difference needs.
struct FdContext {
  RefGaussians base;
  RefView view;
  RefSubset subset;
  raster::RasterConfig config;
  const LossWeights& weights;
  uint64_t base_hash;
  double eps;
};

void gaussian_entries(const FdContext& c, const Group& grp, int group_index,
                      const std::vector<int>& ids, std::vector<Entry>& entries) {
  for (const int i : ids) {
    for (int k = 0; k < grp.stride; ++k) {
      const size_t idx = static_cast<size_t>(i) * grp.stride + k;
      Entry e = central_difference(
          [&](double step) {
            RefGaussians p = c.base;
            (p.*grp.values)[idx] += step;
            const RefOutput r = reference_render(p, c.view, c.config, c.subset);
            return std::pair{loss(r, c.weights), r.decision_hash};
          },
          c.eps, c.base_hash);
      e.name = std::string(grp.name) + "[" + std::to_string(i) + "][" + std::to_string(k) + "]";
      e.fast = (*grp.fast)[idx];
      e.group = group_index;
      entries.push_back(e);
    }
  }
}

void pose_entries(const FdContext& c, const Vector6d& v_pose, std::vector<Entry>& entries) {
  for (int k = 0; k < 6; ++k) {
    Entry e = central_difference(
        [&](double step) {
          RefView v = c.view;
          Vector6d xi = Vector6d::Zero();
          xi[k] = step;
          v.T_c_w = SE3::exp(xi) * c.view.T_c_w;
          const RefOutput r = reference_render(c.base, v, c.config, c.subset);
          return std::pair{loss(r, c.weights), r.decision_hash};
        },
        c.eps, c.base_hash);
    e.name = "pose[" + std::to_string(k) + "]";
    e.fast = v_pose[k];
    e.group = kGaussianGroups;
    entries.push_back(e);
  }
}

int check_entries(const std::vector<Entry>& entries, int groups, const GradCheckOptions& o) {
  std::vector<double> group_max(static_cast<size_t>(groups), 0.0);
  for (const Entry& e : entries) {
    if (e.valid) group_max[e.group] = std::max(group_max[e.group], std::abs(e.fd));
  }
  int failed = 0;
  for (const Entry& e : entries) {
    if (!e.valid) continue;
    const double tol = o.rtol * std::abs(e.fd) + o.atol_rel * group_max[e.group] + o.atol;
    const bool ok = std::abs(e.fast - e.fd) <= tol;
    EXPECT_TRUE(ok) << e.name << ": fast " << e.fast << " vs finite difference " << e.fd << " (tol "
                    << tol << ")";
    if (!ok) ++failed;
  }
  return failed;
}

}  // namespace

LossWeights random_weights(int width, int height, uint32_t seed, float depth_scale) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const size_t n = static_cast<size_t>(width) * height;
  LossWeights w;
  for (size_t i = 0; i < 3 * n; ++i) w.color.push_back(u(rng));
  for (size_t i = 0; i < n; ++i) w.depth.push_back(depth_scale * u(rng));
  for (size_t i = 0; i < n; ++i) w.alpha.push_back(u(rng));
  return w;
}

raster::RenderView make_view(const RasterScene& scene, const Eigen::Vector3f& background) {
  return {scene.camera, scene.T_c_w, background};
}

RefView to_ref_view(const raster::RenderView& view) {
  return {view.camera, view.T_c_w, view.background.cast<double>()};
}

RefSubset to_ref_subset(const raster::RenderSubset& s) {
  return {{s.gaussian_ids.begin(), s.gaussian_ids.end()}, {s.pixel_ids.begin(), s.pixel_ids.end()}};
}

ForwardDiff compare_forward(const raster::RenderOutput& fast, const RefOutput& ref) {
  ForwardDiff d;
  for (size_t p = 0; p < ref.depth.size(); ++p) {
    if (!ref.rendered[p]) {
      const bool zero = fast.color[3 * p] == 0 && fast.color[3 * p + 1] == 0 &&
                        fast.color[3 * p + 2] == 0 && fast.depth[p] == 0 && fast.alpha[p] == 0;
      if (!zero) ++d.nonzero_outside;
      continue;
    }
    if (ref.ambiguous[p]) {
      ++d.ambiguous;
      continue;
    }
    ++d.compared;
    for (int k = 0; k < 3; ++k) {
      d.color = std::max(d.color, std::abs(fast.color[3 * p + k] - ref.color[3 * p + k]));
    }
    d.depth = std::max(d.depth, std::abs(fast.depth[p] - ref.depth[p]));
    d.alpha = std::max(d.alpha, std::abs(fast.alpha[p] - ref.alpha[p]));
    d.transmittance = std::max(d.transmittance,
                               std::abs(fast.final_transmittance[p] - ref.final_transmittance[p]));
  }
  return d;
}

void expect_forward_matches(const raster::RenderOutput& fast, const RefOutput& ref, double tol,
                            const std::string& what) {
  ASSERT_EQ(fast.width, ref.width) << what;
  ASSERT_EQ(fast.height, ref.height) << what;
  ASSERT_EQ(fast.color.size(), ref.color.size()) << what;
  ASSERT_EQ(fast.depth.size(), ref.depth.size()) << what;
  ASSERT_EQ(fast.alpha.size(), ref.alpha.size()) << what;
  ASSERT_EQ(fast.final_transmittance.size(), ref.final_transmittance.size()) << what;
  const ForwardDiff d = compare_forward(fast, ref);
  EXPECT_LT(d.color, tol) << what << ": colour";
  EXPECT_LT(d.depth, tol) << what << ": depth";
  EXPECT_LT(d.alpha, tol) << what << ": opacity";
  EXPECT_LT(d.transmittance, tol) << what << ": final transmittance";
  EXPECT_EQ(d.nonzero_outside, 0) << what << ": pixels outside the subset must stay zero";
  EXPECT_LE(d.ambiguous, kMaxAmbiguousFraction * (d.compared + d.ambiguous)) << what;
  EXPECT_GT(d.compared, 0) << what;
}

raster::RasterConfig fd_config() {
  raster::RasterConfig c;
  c.alpha_min = kFdAlphaMin;
  return c;
}

GradCheckReport check_gradients(const GaussianMap& map, const raster::RenderView& view,
                                const raster::RasterConfig& config,
                                const raster::RenderSubset& subset, const LossWeights& weights,
                                const GradCheckOptions& o, raster::RenderGradients* fast_grads) {
  ThreadPool pool(o.threads);
  raster::Rasterizer rasterizer(config, pool);
  rasterizer.forward(map, view, subset);
  raster::RenderGradients g;
  rasterizer.backward(weights.grad_input(), g);
  if (fast_grads != nullptr) *fast_grads = g;

  FdContext ctx{RefGaussians::from_map(map),
                to_ref_view(view),
                to_ref_subset(subset),
                config,
                weights,
                0,
                o.eps};
  ctx.base_hash = reference_render(ctx.base, ctx.view, config, ctx.subset).decision_hash;
  const Group groups[kGaussianGroups] = {
      {"means", &RefGaussians::means, &g.v_means, 3},
      {"log_scales", &RefGaussians::log_scales, &g.v_log_scales, 3},
      {"quats", &RefGaussians::quats, &g.v_quats, 4},
      {"opacity_logits", &RefGaussians::opacity_logits, &g.v_opacity_logits, 1},
      {"sh_dc", &RefGaussians::sh_dc, &g.v_sh_dc, 3}};
  for (const Group& grp : groups) {
    EXPECT_EQ(grp.fast->size(), map.size() * grp.stride) << grp.name;
    if (grp.fast->size() != map.size() * grp.stride) return {0, 0, 1};
  }
  std::vector<int> ids = o.gaussians;
  if (ids.empty()) {
    for (int i = 0; i < static_cast<int>(map.size()); ++i) ids.push_back(i);
  }
  std::vector<Entry> entries;
  for (int gi = 0; gi < kGaussianGroups; ++gi) gaussian_entries(ctx, groups[gi], gi, ids, entries);
  if (o.check_pose) pose_entries(ctx, g.v_pose, entries);

  GradCheckReport report;
  for (const Entry& e : entries) (e.valid ? report.checked : report.skipped)++;
  report.failed = check_entries(entries, kGaussianGroups + 1, o);
  EXPECT_LE(report.skipped, o.max_skipped_fraction * static_cast<double>(entries.size()))
      << "too many finite differences straddle a discrete decision";
  return report;
}

std::vector<int32_t> random_ids(int count, int n, uint32_t seed) {
  std::vector<int32_t> ids(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) ids[i] = i;
  std::mt19937 rng(seed);
  std::shuffle(ids.begin(), ids.end(), rng);
  ids.resize(static_cast<size_t>(count));
  return ids;
}

}  // namespace splatmap::test
