// Blend::kSurface (core/raster/rasterizer.hpp) against the double reference
// (tests/support/reference_renderer, render_pixel_surface): forward on both pixel kernels, and
// every analytic gradient against central finite differences.
#include <gtest/gtest.h>

#include "tests/raster/raster_check.hpp"

namespace splatmap::test {
namespace {

constexpr double kForwardTol = 1e-4;
const Eigen::Vector3f kBackground(0.2f, 0.5f, 0.7f);

raster::RasterConfig surface(raster::RasterConfig c = {}) {
  c.blend = raster::Blend::kSurface;
  return c;
}

std::vector<raster::TileKernel> kernels() {
  std::vector<raster::TileKernel> k{raster::TileKernel::kPortable};
  if (raster::tile_kernel_available(raster::TileKernel::kAvx2)) {
    k.push_back(raster::TileKernel::kAvx2);
  }
  return k;
}

void expect_matches_reference(const RasterScene& scene, raster::RasterConfig config,
                              const raster::RenderSubset& subset, const std::string& what) {
  for (const raster::TileKernel kernel : kernels()) {
    config.kernel = kernel;
    raster::Rasterizer rasterizer(config);
    const raster::RenderView view = make_view(scene, kBackground);
    const raster::RenderOutput& out = rasterizer.forward(scene.map, view, subset);
    const RefOutput ref = reference_render(RefGaussians::from_map(scene.map), to_ref_view(view),
                                           config, to_ref_subset(subset));
    expect_forward_matches(out, ref, kForwardTol,
                           what + (kernel == raster::TileKernel::kAvx2 ? " (avx2)" : ""));
  }
}

TEST(RasterSurface, MatchesReferenceOnRandomScenes) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    RandomSceneOptions opt;
    opt.num_gaussians = 20 + 20 * static_cast<int>(seed);
    const RasterScene scene = make_random_scene(opt, seed);
    const std::string what = "seed " + std::to_string(seed);
    expect_matches_reference(scene, surface(), {}, what);
    expect_matches_reference(scene, surface(fd_config()), {}, what + " small alpha_min");
  }
}

TEST(RasterSurface, MatchesReferenceOnRoomScene) {
  expect_matches_reference(make_room_scene(3000, 160, 120, 11), surface(), {}, "room 160x120");
}

TEST(RasterSurface, MatchesReferenceWithBothSubsets) {
  const RasterScene scene = make_room_scene(3000, 160, 120, 14);
  const std::vector<int32_t> pixels = raster::strided_pixels(160, 120, 3, 1);
  const std::vector<int32_t> ids = random_ids(1500, 3000, 1);
  expect_matches_reference(scene, surface(), {ids, pixels}, "room, both subsets");
}

TEST(RasterSurface, GradientsOnRandomScenes) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    const RasterScene scene = make_random_scene({}, seed);
    const GradCheckReport r =
        check_gradients(scene.map, make_view(scene, {0.2f, 0.4f, 0.6f}), surface(fd_config()), {},
                        random_weights(64, 48, 100 + seed), {});
    EXPECT_GT(r.checked, 250) << "seed " << seed;
  }
}

TEST(RasterSurface, GradientsDefaultConfigTwoThreadsAndSubsets) {
  GradCheckOptions two_threads;
  two_threads.threads = 2;
  const RasterScene scene = make_random_scene({}, 5);
  const GradCheckReport r = check_gradients(scene.map, make_view(scene, {0.5f, 0.5f, 0.5f}),
                                            surface(), {}, random_weights(64, 48, 5), two_threads);
  EXPECT_GT(r.checked, 250);
  const std::vector<int32_t> pixels = raster::strided_pixels(64, 48, 2, 1);
  const int n = static_cast<int>(scene.map.size());
  const std::vector<int32_t> ids = random_ids(n / 2, n, 2);
  check_gradients(scene.map, make_view(scene, {0.5f, 0.5f, 0.5f}), surface(fd_config()),
                  {ids, pixels}, random_weights(64, 48, 6), {});
}

}  // namespace
}  // namespace splatmap::test
