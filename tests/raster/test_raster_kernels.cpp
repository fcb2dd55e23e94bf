// The two builds of the pixel loops (raster::TileKernel): the AVX2 kernel renders the same images
// as the portable one, bit for bit; the contribution statistic agrees to float rounding (its lane
// sums are grouped differently) and so must the gradients (bit-identical today: the AVX2
// backward runs 4 lanes, but the test allows a regrouping). The other raster tests run the kernel
// kAuto picks (AVX2 on an AVX2 machine), so they check that one against the reference; this test
// ties the portable one to it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "tests/raster/raster_check.hpp"

namespace splatmap::test {
namespace {

using raster::TileKernel;

/// Elements of a and b that differ by more than tol x (the largest |a|) + 1e-7.
template <class T>
int mismatches(const std::vector<T>& a, const std::vector<T>& b, double tol) {
  if (a.size() != b.size()) return static_cast<int>(std::max(a.size(), b.size()));
  double scale = 0.0;
  for (const T v : a) scale = std::max(scale, std::abs(static_cast<double>(v)));
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::abs(static_cast<double>(a[i]) - static_cast<double>(b[i]));
    n += d > tol * scale + (tol > 0.0 ? 1e-7 : 0.0) ? 1 : 0;
  }
  return n;
}

void expect_kernels_agree(const RasterScene& scene, raster::RasterConfig config,
                          const raster::RenderSubset& subset, const std::string& what) {
  config.kernel = TileKernel::kPortable;
  raster::Rasterizer portable(config);
  config.kernel = TileKernel::kAvx2;
  raster::Rasterizer avx2(config);
  const raster::RenderView view = make_view(scene, Eigen::Vector3f(0.2f, 0.5f, 0.7f));
  const LossWeights weights = random_weights(view.camera.width, view.camera.height, 5);
  const raster::RenderOutput& a = portable.forward(scene.map, view, subset);
  const raster::RenderOutput& b = avx2.forward(scene.map, view, subset);
  // Images: the same operations per pixel, so exactly equal.
  EXPECT_EQ(mismatches(a.color, b.color, 0.0), 0) << what << ": colour";
  EXPECT_EQ(mismatches(a.depth, b.depth, 0.0), 0) << what << ": depth";
  EXPECT_EQ(mismatches(a.alpha, b.alpha, 0.0), 0) << what << ": opacity";
  EXPECT_EQ(mismatches(a.final_transmittance, b.final_transmittance, 0.0), 0) << what;
  EXPECT_EQ(mismatches(a.last_contributor, b.last_contributor, 0.0), 0) << what;
  EXPECT_EQ(mismatches(a.visible, b.visible, 0.0), 0) << what << ": visible";
  EXPECT_EQ(mismatches(a.contribution, b.contribution, 1e-5), 0) << what << ": contribution";
  raster::RenderGradients ga, gb;
  portable.backward(weights.grad_input(), ga);
  avx2.backward(weights.grad_input(), gb);
  EXPECT_EQ(mismatches(ga.v_means, gb.v_means, 1e-5), 0) << what << ": means";
  EXPECT_EQ(mismatches(ga.v_log_scales, gb.v_log_scales, 1e-5), 0) << what << ": log-scales";
  EXPECT_EQ(mismatches(ga.v_quats, gb.v_quats, 1e-5), 0) << what << ": quaternions";
  EXPECT_EQ(mismatches(ga.v_opacity_logits, gb.v_opacity_logits, 1e-5), 0) << what;
  EXPECT_EQ(mismatches(ga.v_sh_dc, gb.v_sh_dc, 1e-5), 0) << what << ": SH DC";
  EXPECT_LE((ga.v_pose - gb.v_pose).norm(), 1e-5 * ga.v_pose.norm() + 1e-7) << what << ": pose";
  EXPECT_GT(ga.v_pose.norm(), 0.0) << what;  // the comparison compared something
}

TEST(RasterKernels, Avx2RendersThePortableKernelsImagesAndGradients) {
  if (!raster::tile_kernel_available(TileKernel::kAvx2)) {
    // Not an AVX2 machine (or not x86-64): auto runs the portable kernel and asking for avx2 is
    // a config error naming the field. Nothing else to compare.
    EXPECT_EQ(raster::resolve_tile_kernel(TileKernel::kAuto), TileKernel::kPortable);
    raster::RasterConfig config;
    config.kernel = TileKernel::kAvx2;
    const Status error = config.validate();
    ASSERT_TRUE(error.has_value());
    EXPECT_NE(error->detail.find("raster.kernel"), std::string::npos) << error->detail;
    return;
  }
  EXPECT_EQ(raster::resolve_tile_kernel(TileKernel::kAuto), TileKernel::kAvx2);
  EXPECT_FALSE(raster::RasterConfig{}.validate().has_value());
  const RasterScene room = make_room_scene(12000, 320, 240, 21);
  expect_kernels_agree(room, raster::RasterConfig{}, {}, "room 320x240");
  raster::RasterConfig early_stop;
  early_stop.transmittance_min = 0.3f;
  early_stop.alpha_max = 0.95f;
  expect_kernels_agree(room, early_stop, {}, "room, transmittance_min 0.3");
  const std::vector<int32_t> pixels = raster::strided_pixels(320, 240, 3, 1);
  raster::RenderSubset subset;
  subset.pixel_ids = pixels;
  expect_kernels_agree(room, raster::RasterConfig{}, subset, "room, every 3rd px");
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    RandomSceneOptions opt;
    opt.num_gaussians = 20 + 20 * static_cast<int>(seed);
    expect_kernels_agree(make_random_scene(opt, seed), fd_config(), {},
                         "random seed " + std::to_string(seed));
  }
}

}  // namespace
}  // namespace splatmap::test
