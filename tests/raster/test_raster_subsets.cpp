// Subset gradients, backward options and thread-count determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <utility>

#include "service/runtime/thread_pool.hpp"
#include "tests/raster/raster_check.hpp"

namespace splatmap::test {
namespace {

const Eigen::Vector3f kBackground(0.3f, 0.4f, 0.5f);

std::vector<const std::vector<float>*> grad_arrays(const raster::RenderGradients& g) {
  return {&g.v_means, &g.v_log_scales, &g.v_quats, &g.v_opacity_logits, &g.v_sh_dc};
}
std::vector<std::vector<float>*> grad_arrays(raster::RenderGradients& g) {
  return {&g.v_means, &g.v_log_scales, &g.v_quats, &g.v_opacity_logits, &g.v_sh_dc};
}
/// Floats per Gaussian in each array of grad_arrays().
constexpr int kGradStrides[] = {3, 3, 4, 1, 3};

/// Expects b == a up to float reordering: |a - b| <= 1e-4 |a| + 1e-5 max|a| per array.
void expect_grads_close(const raster::RenderGradients& a, const raster::RenderGradients& b,
                        const std::string& what) {
  const auto aa = grad_arrays(a), bb = grad_arrays(b);  // const overloads
  for (size_t k = 0; k < aa.size(); ++k) {
    ASSERT_EQ(aa[k]->size(), bb[k]->size()) << what;
    float scale = 0.0f;
    for (float v : *aa[k]) scale = std::max(scale, std::abs(v));
    for (size_t i = 0; i < aa[k]->size(); ++i) {
      EXPECT_NEAR((*bb[k])[i], (*aa[k])[i], 1e-4f * std::abs((*aa[k])[i]) + 1e-5f * scale)
          << what << " array " << k << " entry " << i;
    }
  }
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(b.v_pose[k], a.v_pose[k], 1e-4 * std::abs(a.v_pose[k]) + 1e-5 * a.v_pose.norm())
        << what << " pose " << k;
  }
}

TEST(RasterSubsets, FiniteDifferencesWithBothSubsets) {
  RandomSceneOptions opt;
  opt.num_gaussians = 24;
  const RasterScene scene = make_random_scene(opt, 31);
  const std::vector<int32_t> ids = random_ids(12, 24, 1);
  const std::vector<int32_t> pixels = raster::strided_pixels(64, 48, 2, 1);
  raster::RenderGradients g;
  check_gradients(scene.map, make_view(scene, kBackground), fd_config(), {ids, pixels},
                  random_weights(64, 48, 31), {}, &g);
  std::vector<uint8_t> in(24, 0);
  for (int32_t i : ids) in[i] = 1;
  for (int i = 0; i < 24; ++i) {
    if (in[i]) continue;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(g.v_means[3 * i + k], 0.0f) << "not in subset " << i;
    EXPECT_EQ(g.v_opacity_logits[i], 0.0f) << "not in subset " << i;
  }
}

TEST(RasterSubsets, PixelSubsetGradientsEqualMaskedFullRender) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 32);
  const raster::RenderView view = make_view(scene, kBackground);
  const std::vector<int32_t> pixels = raster::strided_pixels(160, 120, 3, 2);
  const LossWeights w = random_weights(160, 120, 32);
  LossWeights masked = w;
  std::vector<uint8_t> in(160 * 120, 0);
  for (int32_t p : pixels) in[p] = 1;
  for (size_t p = 0; p < in.size(); ++p) {
    if (in[p]) continue;
    masked.color[3 * p] = masked.color[3 * p + 1] = masked.color[3 * p + 2] = 0.0f;
    masked.depth[p] = masked.alpha[p] = 0.0f;
  }
  raster::Rasterizer r(raster::RasterConfig{});
  raster::RenderGradients full, sub;
  r.forward(scene.map, view);
  r.backward(masked.grad_input(), full);
  r.forward(scene.map, view, {{}, pixels});
  r.backward(w.grad_input(), sub);
  expect_grads_close(full, sub, "pixel subset");
}

TEST(RasterSubsets, GaussianSubsetGradientsEqualSubMap) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 33);
  const raster::RenderView view = make_view(scene, kBackground);
  const std::vector<int32_t> ids = random_ids(1200, 3000, 2);
  std::vector<int32_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  GaussianMap sub_map(0);
  for (int32_t i : sorted) sub_map.push_back(scene.map.get(static_cast<size_t>(i)));
  const LossWeights w = random_weights(160, 120, 33);
  raster::Rasterizer r(raster::RasterConfig{});
  raster::RenderGradients g_sub, g_only;
  r.forward(scene.map, view, {ids, {}});
  r.backward(w.grad_input(), g_sub);
  r.forward(sub_map, view);
  r.backward(w.grad_input(), g_only);
  // Gather the subset's gradients into sub-map order; the others must be exactly zero.
  raster::RenderGradients gathered = g_only;
  const auto src = grad_arrays(std::as_const(g_sub));
  const auto dst = grad_arrays(gathered);
  std::vector<uint8_t> in(3000, 0);
  for (int32_t i : ids) in[i] = 1;
  for (size_t k = 0; k < src.size(); ++k) {
    const int st = kGradStrides[k];
    ASSERT_EQ(src[k]->size(), 3000u * st);
    for (size_t j = 0; j < sorted.size(); ++j) {
      for (int c = 0; c < st; ++c) (*dst[k])[j * st + c] = (*src[k])[sorted[j] * st + c];
    }
    for (int i = 0; i < 3000; ++i) {
      for (int c = 0; !in[i] && c < st; ++c) EXPECT_EQ((*src[k])[i * st + c], 0.0f) << i;
    }
  }
  gathered.v_pose = g_sub.v_pose;
  expect_grads_close(g_only, gathered, "gaussian subset");
}

TEST(RasterBackward, PartsCanBeSkipped) {
  const RasterScene scene = make_room_scene(2000, 160, 120, 34);
  const LossWeights w = random_weights(160, 120, 34);
  raster::Rasterizer r(raster::RasterConfig{});
  r.forward(scene.map, make_view(scene, kBackground));
  raster::RenderGradients both, gaussians_only, pose_only;
  r.backward(w.grad_input(), both);
  r.backward(w.grad_input(), gaussians_only, true, false);
  r.backward(w.grad_input(), pose_only, false, true);
  EXPECT_EQ(gaussians_only.v_means, both.v_means);
  EXPECT_EQ(gaussians_only.v_opacity_logits, both.v_opacity_logits);
  EXPECT_EQ(pose_only.v_pose, both.v_pose);
  EXPECT_GT(both.v_pose.norm(), 0.0);
}

TEST(RasterBackward, NullGradientInputsMeanZero) {
  const RasterScene scene = make_random_scene({}, 35);
  LossWeights w = random_weights(64, 48, 35);
  raster::Rasterizer r(raster::RasterConfig{});
  r.forward(scene.map, make_view(scene, kBackground));
  raster::RenderGradients color_only, zeroed;
  r.backward({w.color.data(), nullptr, nullptr}, color_only);
  std::fill(w.depth.begin(), w.depth.end(), 0.0f);
  std::fill(w.alpha.begin(), w.alpha.end(), 0.0f);
  r.backward(w.grad_input(), zeroed);
  expect_grads_close(zeroed, color_only, "null depth/alpha gradients");
}

struct Snapshot {
  raster::RenderOutput out;
  raster::RenderGradients grads;
};

Snapshot run(const RasterScene& scene, const raster::RenderSubset& subset, int threads) {
  ThreadPool pool(threads);
  raster::Rasterizer r(raster::RasterConfig{}, pool);
  Snapshot s{r.forward(scene.map, make_view(scene, kBackground), subset), {}};
  const LossWeights w = random_weights(scene.camera.width, scene.camera.height, 36);
  r.backward(w.grad_input(), s.grads);
  return s;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(RasterDeterminism, BitIdenticalForAnyThreadCount) {
  const RasterScene scene = make_room_scene(4000, 160, 120, 36);
  const std::vector<int32_t> pixels = raster::strided_pixels(160, 120, 2, 1);
  const std::vector<int32_t> ids = random_ids(2500, 4000, 3);
  const raster::RenderSubset subsets[] = {{}, {ids, pixels}};
  for (const raster::RenderSubset& subset : subsets) {
    const Snapshot one = run(scene, subset, 1);
    for (int threads : {2, 3}) {
      const Snapshot s = run(scene, subset, threads);
      const std::string what = "threads " + std::to_string(threads);
      EXPECT_TRUE(same_bits(one.out.color, s.out.color)) << what;
      EXPECT_TRUE(same_bits(one.out.depth, s.out.depth)) << what;
      EXPECT_TRUE(same_bits(one.out.alpha, s.out.alpha)) << what;
      EXPECT_TRUE(same_bits(one.out.final_transmittance, s.out.final_transmittance)) << what;
      EXPECT_TRUE(same_bits(one.out.last_contributor, s.out.last_contributor)) << what;
      EXPECT_TRUE(same_bits(one.out.visible, s.out.visible)) << what;
      EXPECT_TRUE(same_bits(one.out.contribution, s.out.contribution)) << what;
      EXPECT_TRUE(same_bits(one.out.radius_px, s.out.radius_px)) << what;
      const auto a = grad_arrays(one.grads), b = grad_arrays(s.grads);
      for (size_t k = 0; k < a.size(); ++k)
        EXPECT_TRUE(same_bits(*a[k], *b[k])) << what << " " << k;
      EXPECT_EQ(std::memcmp(one.grads.v_pose.data(), s.grads.v_pose.data(), 6 * sizeof(double)), 0)
          << what;
    }
  }
}

}  // namespace
}  // namespace splatmap::test
