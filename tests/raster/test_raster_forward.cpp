// Fast forward vs the double reference (tests/support/reference_renderer), subsets, statistics
// and config validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "tests/raster/raster_check.hpp"

namespace splatmap::test {
namespace {

constexpr double kForwardTol = 1e-4;  // issue 3: colour, depth and opacity to 1e-4
const Eigen::Vector3f kBackground(0.2f, 0.5f, 0.7f);

void expect_matches_reference(const RasterScene& scene, const raster::RasterConfig& config,
                              const raster::RenderSubset& subset, const std::string& what) {
  raster::Rasterizer rasterizer(config);
  const raster::RenderView view = make_view(scene, kBackground);
  const raster::RenderOutput& out = rasterizer.forward(scene.map, view, subset);
  const RefOutput ref = reference_render(RefGaussians::from_map(scene.map), to_ref_view(view),
                                         config, to_ref_subset(subset));
  expect_forward_matches(out, ref, kForwardTol, what);
}

TEST(RasterForward, MatchesReferenceOnRandomScenes) {
  raster::RasterConfig early_stop;
  early_stop.transmittance_min = 0.2f;  // early termination on most covered pixels
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    RandomSceneOptions opt;
    opt.num_gaussians = 10 + 15 * static_cast<int>(seed);
    const RasterScene scene = make_random_scene(opt, seed);
    const std::string what = "seed " + std::to_string(seed);
    expect_matches_reference(scene, raster::RasterConfig{}, {}, what);
    expect_matches_reference(scene, fd_config(), {}, what + " small alpha_min");
    expect_matches_reference(scene, early_stop, {}, what + " transmittance_min 0.2");
  }
}

// Most Gaussians outside a cropped view, large ones reaching in across its border: the cull
// before the covariance (rasterizer.cpp, may_reach_image) must drop none the reference draws.
TEST(RasterForward, MatchesReferenceWithMostGaussiansOffTheImage) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    RandomSceneOptions opt;
    opt.num_gaussians = 200;
    opt.max_scale_m = 0.6;
    RasterScene scene = make_random_scene(opt, seed);
    // A 20x16 window of the 64x48 image, in a different place per seed.
    scene.camera.width = 20;
    scene.camera.height = 16;
    scene.camera.cx -= 6.0 * static_cast<double>(seed % 4);
    scene.camera.cy -= 5.0 * static_cast<double>(seed % 3);
    const std::string what = "crop, seed " + std::to_string(seed);
    expect_matches_reference(scene, raster::RasterConfig{}, {}, what);
    expect_matches_reference(scene, fd_config(), {}, what + " small alpha_min");
  }
}

TEST(RasterForward, MatchesReferenceOnRoomScene) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 11);
  expect_matches_reference(scene, raster::RasterConfig{}, {}, "room 160x120");
}

TEST(RasterForward, MatchesReferenceOnRoomSceneWithEarlyTermination) {
  const RasterScene scene = make_room_scene(6000, 160, 120, 12);
  raster::RasterConfig config;
  config.transmittance_min = 0.3f;
  config.alpha_max = 0.95f;
  expect_matches_reference(scene, config, {}, "room, transmittance_min 0.3");
}

TEST(RasterForward, MatchesReferenceAtPyramidLevel) {
  RasterScene scene = make_room_scene(3000, 320, 240, 13);
  scene.camera = scene.camera.scaled(1);
  expect_matches_reference(scene, raster::RasterConfig{}, {}, "room at level 1");
}

TEST(RasterForward, MatchesReferenceWithBothSubsets) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 14);
  const std::vector<int32_t> pixels = raster::strided_pixels(160, 120, 3, 1);
  const std::vector<int32_t> ids = random_ids(1500, 3000, 1);
  expect_matches_reference(scene, raster::RasterConfig{}, {ids, pixels}, "room, both subsets");
}

TEST(RasterForward, EmptyMapRendersBackground) {
  RandomSceneOptions empty;
  empty.num_gaussians = 0;
  const RasterScene scene = make_random_scene(empty, 1);
  raster::Rasterizer rasterizer(raster::RasterConfig{});
  const raster::RenderOutput& out = rasterizer.forward(scene.map, make_view(scene, kBackground));
  ASSERT_EQ(out.color.size(), 3u * 64 * 48);
  for (size_t p = 0; p < out.depth.size(); ++p) {
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(out.color[3 * p + k], kBackground[k]);
    EXPECT_EQ(out.depth[p], 0.0f);
    EXPECT_EQ(out.alpha[p], 0.0f);
    EXPECT_EQ(out.final_transmittance[p], 1.0f);
  }
  const LossWeights w = random_weights(64, 48, 1);
  raster::RenderGradients g;
  rasterizer.backward(w.grad_input(), g);
  EXPECT_TRUE(g.v_means.empty());
  EXPECT_EQ(g.v_pose, Vector6d::Zero());
}

TEST(RasterForward, PixelSubsetEqualsFullRenderOnThosePixels) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 15);
  const raster::RenderView view = make_view(scene, kBackground);
  raster::Rasterizer full_r(raster::RasterConfig{}), sub_r(raster::RasterConfig{});
  const raster::RenderOutput& full = full_r.forward(scene.map, view);
  const std::vector<int32_t> lists[] = {raster::strided_pixels(160, 120, 4, 2),
                                        random_ids(2000, 160 * 120, 2)};
  for (const auto& pixels : lists) {
    const raster::RenderOutput& sub = sub_r.forward(scene.map, view, {{}, pixels});
    std::vector<uint8_t> in(160 * 120, 0);
    for (int32_t p : pixels) in[p] = 1;
    for (size_t p = 0; p < in.size(); ++p) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(sub.color[3 * p + k], in[p] ? full.color[3 * p + k] : 0.0f, 1e-6) << p;
      }
      EXPECT_NEAR(sub.depth[p], in[p] ? full.depth[p] : 0.0f, 1e-6) << p;
      EXPECT_NEAR(sub.alpha[p], in[p] ? full.alpha[p] : 0.0f, 1e-6) << p;
      EXPECT_NEAR(sub.final_transmittance[p], in[p] ? full.final_transmittance[p] : 0.0f, 1e-6);
    }
  }
}

TEST(RasterForward, GaussianSubsetEqualsMapOfThoseGaussians) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 16);
  const raster::RenderView view = make_view(scene, kBackground);
  std::vector<int32_t> ids = random_ids(1000, 3000, 3);  // unsorted on purpose
  std::vector<int32_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  GaussianMap sub_map(0);
  for (int32_t i : sorted) sub_map.push_back(scene.map.get(static_cast<size_t>(i)));
  raster::Rasterizer a(raster::RasterConfig{}), b(raster::RasterConfig{});
  const raster::RenderOutput& with_subset = a.forward(scene.map, view, {ids, {}});
  const raster::RenderOutput& only = b.forward(sub_map, view);
  for (size_t p = 0; p < with_subset.depth.size(); ++p) {
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(with_subset.color[3 * p + k], only.color[3 * p + k], 1e-6);
    EXPECT_NEAR(with_subset.depth[p], only.depth[p], 1e-6);
    EXPECT_NEAR(with_subset.alpha[p], only.alpha[p], 1e-6);
  }
  std::vector<uint8_t> in(3000, 0);
  for (int32_t i : ids) in[i] = 1;
  for (size_t j = 0; j < sorted.size(); ++j) {
    EXPECT_EQ(with_subset.visible[sorted[j]], only.visible[j]);
    EXPECT_NEAR(with_subset.contribution[sorted[j]], only.contribution[j], 1e-5);
    EXPECT_NEAR(with_subset.radius_px[sorted[j]], only.radius_px[j], 1e-5);
  }
  for (int i = 0; i < 3000; ++i) {
    if (in[i]) continue;
    EXPECT_EQ(with_subset.visible[i], 0);
    EXPECT_EQ(with_subset.contribution[i], 0.0f);
    EXPECT_EQ(with_subset.radius_px[i], 0.0f);
  }
}

TEST(RasterForward, StridedPixelsIsTheGrid) {
  const std::vector<int32_t> got = raster::strided_pixels(10, 7, 3, 1);
  std::set<int32_t> expected;
  for (int y = 1; y < 7; y += 3) {
    for (int x = 1; x < 10; x += 3) expected.insert(y * 10 + x);
  }
  EXPECT_EQ(std::set<int32_t>(got.begin(), got.end()), expected);
  EXPECT_EQ(got.size(), expected.size());
  EXPECT_EQ(raster::strided_pixels(4, 3, 1).size(), 12u);
}

TEST(RasterForward, BuffersAreReusedAcrossSizes) {
  const RasterScene big = make_room_scene(3000, 160, 120, 17);
  const RasterScene small = make_random_scene({}, 18);
  raster::Rasterizer reused(raster::RasterConfig{}), fresh(raster::RasterConfig{});
  const raster::RenderOutput first = reused.forward(big.map, make_view(big, kBackground));
  reused.forward(small.map, make_view(small, kBackground));
  const raster::RenderOutput& small_fresh = fresh.forward(small.map, make_view(small, kBackground));
  const raster::RenderOutput small_reused =
      reused.forward(small.map, make_view(small, kBackground));
  EXPECT_EQ(small_reused.color, small_fresh.color);
  EXPECT_EQ(small_reused.contribution, small_fresh.contribution);
  const raster::RenderOutput& again = reused.forward(big.map, make_view(big, kBackground));
  EXPECT_EQ(again.color, first.color);
  EXPECT_EQ(again.depth, first.depth);
  EXPECT_EQ(again.contribution, first.contribution);
}

}  // namespace
}  // namespace splatmap::test
