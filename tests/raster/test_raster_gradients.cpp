// Every analytic gradient (Gaussian parameters and the 6-vector pose) vs central finite differences
// of the double reference forward, on random scenes and named edge cases.
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>

#include "tests/raster/raster_check.hpp"

namespace splatmap::test {
namespace {

/// Small scene in a fixed, non-trivial camera pose; Gaussians are placed by pixel and depth.
struct EdgeScene {
  GaussianMap map{0};
  raster::RenderView view;

  EdgeScene() {
    view.camera = centered_camera(64, 48, 60.0);
    Vector6d xi;
    xi << 0.3, -0.2, 0.5, 0.1, -0.25, 0.15;
    view.T_c_w = SE3::exp(xi);
    view.background = {0.3f, 0.2f, 0.1f};
  }
  /// Adds a Gaussian whose mean projects to pixel (u, v) at camera depth z; returns its index.
  int add(double u, double v, double z, const Eigen::Vector3d& scale_m, double opacity,
          const Eigen::Vector3d& rgb, const Eigen::Vector4d& quat = {0.9, 0.3, -0.2, 0.25}) {
    const Eigen::Vector3d p_c = view.camera.backproject(u, v, z);
    return add_camera_point(p_c, scale_m, opacity, rgb, quat);
  }
  int add_camera_point(const Eigen::Vector3d& p_c, const Eigen::Vector3d& scale_m, double opacity,
                       const Eigen::Vector3d& rgb,
                       const Eigen::Vector4d& quat = {0.9, 0.3, -0.2, 0.25}) {
    GaussianParams p;
    p.mean = (view.T_c_w.inverse() * p_c).cast<float>();
    p.log_scale = scale_m.array().log().matrix().cast<float>();
    p.quat = quat.cast<float>();
    p.opacity_logit = logit(static_cast<float>(opacity));
    for (int c = 0; c < 3; ++c) p.sh_dc[c] = rgb_to_sh_dc(static_cast<float>(rgb[c]));
    map.push_back(p);
    return static_cast<int>(map.size()) - 1;
  }
  /// Two ordinary Gaussians so that every case has context (occlusion, pose gradient).
  void add_context() {
    add(20, 18, 2.5, {0.15, 0.1, 0.05}, 0.7, {0.8, 0.3, 0.5});
    add(42, 30, 1.8, {0.08, 0.12, 0.1}, 0.5, {0.2, 0.9, 0.4}, {0.5, -0.5, 0.5, 0.5});
  }
  GradCheckReport check(const raster::RasterConfig& config, uint32_t seed,
                        raster::RenderGradients* grads = nullptr,
                        const GradCheckOptions& options = {}) const {
    return check_gradients(map, view, config, {}, random_weights(64, 48, seed), options, grads);
  }
};

void expect_all_zero(const raster::RenderGradients& g, int i, const char* what) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(g.v_means[3 * i + k], 0.0f) << what;
    EXPECT_EQ(g.v_log_scales[3 * i + k], 0.0f) << what;
    EXPECT_EQ(g.v_sh_dc[3 * i + k], 0.0f) << what;
  }
  for (int k = 0; k < 4; ++k) EXPECT_EQ(g.v_quats[4 * i + k], 0.0f) << what;
  EXPECT_EQ(g.v_opacity_logits[i], 0.0f) << what;
}

double max_abs(const raster::RenderGradients& g, int i) {
  double m = 0.0;
  for (int k = 0; k < 3; ++k) {
    m = std::max({m, std::abs(double{g.v_means[3 * i + k]}),
                  std::abs(double{g.v_log_scales[3 * i + k]}),
                  std::abs(double{g.v_sh_dc[3 * i + k]})});
  }
  for (int k = 0; k < 4; ++k) m = std::max(m, std::abs(double{g.v_quats[4 * i + k]}));
  return std::max(m, std::abs(double{g.v_opacity_logits[i]}));
}

/// The Gaussians must have rendered (so the checks above were about them).
void expect_touches(const raster::RenderGradients& g, std::initializer_list<int> ids) {
  for (int i : ids) EXPECT_GT(max_abs(g, i), 1e-3) << "Gaussian " << i << " has no gradient";
}

TEST(RasterGradients, RandomScenesSmallAlphaMin) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    const RasterScene scene = make_random_scene({}, seed);
    const GradCheckReport r =
        check_gradients(scene.map, make_view(scene, {0.2f, 0.4f, 0.6f}), fd_config(), {},
                        random_weights(64, 48, 100 + seed), {});
    EXPECT_GT(r.checked, 250) << "seed " << seed;
  }
}

TEST(RasterGradients, RandomScenesDefaultConfigTwoThreads) {
  const raster::RasterConfig config;
  GradCheckOptions two_threads;
  two_threads.threads = 2;
  for (uint32_t seed = 5; seed <= 6; ++seed) {
    const RasterScene scene = make_random_scene({}, seed);
    const GradCheckReport r =
        check_gradients(scene.map, make_view(scene, {0.5f, 0.5f, 0.5f}), config, {},
                        random_weights(64, 48, seed), two_threads);
    EXPECT_GT(r.checked, 250) << "seed " << seed;
  }
}

TEST(RasterGradients, EarlyTermination) {
  raster::RasterConfig config = fd_config();
  config.transmittance_min = 0.25f;
  RandomSceneOptions opt;
  opt.num_gaussians = 30;
  const RasterScene scene = make_random_scene(opt, 7);
  check_gradients(scene.map, make_view(scene, {0.1f, 0.2f, 0.3f}), config, {},
                  random_weights(64, 48, 7), {});
}

TEST(RasterGradients, GaussianBehindTheCamera) {
  EdgeScene s;
  s.add_context();
  const int behind = s.add_camera_point({0.1, 0.0, -0.5}, {0.5, 0.5, 0.5}, 0.9, {1, 1, 1});
  raster::RenderGradients g;
  s.check(fd_config(), 1, &g);
  expect_all_zero(g, behind, "behind the camera");
}

TEST(RasterGradients, GaussianCrossingTheNearPlane) {
  EdgeScene s;
  s.add_context();
  const int crossing =
      s.add_camera_point({0.002, 0.001, 0.05}, {0.03, 0.02, 0.04}, 0.6, {0.3, 0.6, 0.9});
  const int culled = s.add_camera_point({0.0, 0.0, 0.009}, {0.03, 0.03, 0.03}, 0.9, {1, 1, 1});
  raster::RenderGradients g;
  s.check(fd_config(), 2, &g);
  EXPECT_GT(max_abs(g, crossing), 0.0);
  expect_all_zero(g, culled, "mean just before the near plane");
}

TEST(RasterGradients, GaussianOnATileBorder) {
  EdgeScene s;
  s.add_context();
  const int first = s.add(2.0 * raster::kTileSize, raster::kTileSize, 1.5, {0.02, 0.015, 0.01}, 0.8,
                          {0.9, 0.1, 0.1});
  s.add(raster::kTileSize, 2.0 * raster::kTileSize, 2.0, {0.03, 0.01, 0.02}, 0.7, {0.1, 0.9, 0.1});
  s.add(3.0 * raster::kTileSize, raster::kTileSize, 1.0, {0.004, 0.004, 0.004}, 0.9, {1, 1, 0});
  raster::RenderGradients g;
  s.check(fd_config(), 3, &g);
  expect_touches(g, {first, first + 1, first + 2});
  s.check(raster::RasterConfig{}, 4);  // default cutoff: exact tile culling matters
}

TEST(RasterGradients, GaussianPartlyOffScreen) {
  EdgeScene s;
  s.add_context();
  const int left = s.add(-3.0, 20.0, 2.0, {0.15, 0.1, 0.12}, 0.8, {0.9, 0.5, 0.1});
  const int corner = s.add(66.0, 50.0, 1.5, {0.1, 0.12, 0.08}, 0.7, {0.2, 0.5, 0.9});
  raster::RenderGradients g;
  s.check(fd_config(), 5, &g);
  expect_touches(g, {left, corner});
}

TEST(RasterGradients, MeanBeyondTheFrustumClamp) {
  // x/z beyond kFrustumClamp times the half field of view: J uses the clamped ratio.
  EdgeScene s;
  s.add_context();
  const double lim_x = raster::kFrustumClamp * 0.5 * 64 / 60.0;
  const int i =
      s.add_camera_point({1.4 * lim_x * 2.0, 0.1, 2.0}, {1.0, 0.8, 0.9}, 0.9, {0.7, 0.7, 0.2});
  raster::RenderGradients g;
  s.check(fd_config(), 6, &g);
  expect_touches(g, {i});
}

TEST(RasterGradients, DegenerateFlatScale) {
  EdgeScene s;
  s.add_context();
  const int flat =
      s.add(30.0, 22.0, 1.7, {0.12, 0.08, 1e-7}, 0.8, {0.6, 0.4, 0.9}, {0.92, 0.38, 0.0, 0.0});
  const int needle = s.add(12.0, 36.0, 2.2, {1e-7, 1e-7, 0.1}, 0.6, {0.9, 0.9, 0.1});
  raster::RenderGradients g;
  s.check(fd_config(), 7, &g);
  expect_touches(g, {flat, needle});
}

// Per-pixel depth of flat Gaussians: a surfel tilted 60 degrees and one near grazing (its slope
// clamped), over a context, so depth gradients flow through the slope (projection.hpp).
TEST(RasterGradients, TiltedSurfelsPerPixelDepth) {
  EdgeScene s;
  s.add_context();
  const int tilted =
      s.add(26.0, 20.0, 1.4, {0.1, 0.08, 1e-3}, 0.85, {0.7, 0.2, 0.4}, {0.866, 0.5, 0.0, 0.0});
  const int grazing =
      s.add(40.0, 30.0, 1.9, {0.12, 0.1, 1e-3}, 0.7, {0.2, 0.6, 0.9}, {0.72, 0.0, 0.69, 0.0});
  raster::RenderGradients g;
  s.check(fd_config(), 12, &g);
  expect_touches(g, {tilted, grazing});
}

TEST(RasterGradients, NearIdentityRotation) {
  EdgeScene s;
  s.add_context();
  const int i =
      s.add(33.0, 25.0, 1.6, {0.15, 0.05, 0.1}, 0.8, {0.3, 0.8, 0.6}, {1.0, 1e-4, -2e-4, 5e-5});
  raster::RenderGradients g;
  s.check(fd_config(), 8, &g);
  expect_touches(g, {i});
  EXPECT_GT(std::abs(g.v_quats[4 * i + 1]), 1e-3);  // rotation gradient of an anisotropic one
}

TEST(RasterGradients, FullyOccludedGaussianHasTinyGradient) {
  // Two large, nearly opaque Gaussians in front: T = 4e-4 behind them, so the occluded Gaussian
  // stops every pixel where its alpha exceeds 0.75 and adds at most 4e-4 * alpha elsewhere.
  EdgeScene alone;
  const int lone = alone.add(32.0, 24.0, 2.0, {0.1, 0.1, 0.1}, 0.9, {0.2, 0.9, 0.2});
  raster::RenderGradients g_alone;
  alone.check(fd_config(), 9, &g_alone);

  EdgeScene s;
  const int hidden = s.add(32.0, 24.0, 2.0, {0.1, 0.1, 0.1}, 0.9, {0.2, 0.9, 0.2});
  s.add(30.0, 22.0, 1.0, {5.0, 5.0, 5.0}, 0.98, {0.9, 0.1, 0.1});
  s.add(34.0, 26.0, 1.1, {5.0, 5.0, 5.0}, 0.98, {0.1, 0.1, 0.9});
  raster::RenderGradients g;
  s.check(fd_config(), 9, &g);
  EXPECT_GT(max_abs(g_alone, lone), 0.1);
  EXPECT_LT(max_abs(g, hidden), 2e-3 * max_abs(g_alone, lone));
}

TEST(RasterGradients, SaturatingAlphaHasNoOpacityGradient) {
  // A huge Gaussian with o ~ 1: alpha > alpha_max on every pixel, so it is clamped everywhere and
  // nothing that only acts through alpha has a gradient: not its opacity, and, since it is
  // isotropic, not a uniform change of scale or a rotation. (Each axis scale alone does act: it
  // tilts the per-pixel depth, projection.hpp depth_slope.)
  EdgeScene s;
  const int sat = s.add(32.0, 24.0, 2.0, {20.0, 20.0, 20.0}, 0.99999, {0.5, 0.6, 0.7});
  s.add(20.0, 18.0, 3.0, {0.15, 0.1, 0.05}, 0.7, {0.8, 0.3, 0.5});
  raster::RenderGradients g;
  s.check(fd_config(), 10, &g);
  EXPECT_EQ(g.v_opacity_logits[sat], 0.0f);
  const float* v_s = &g.v_log_scales[3 * sat];
  EXPECT_NEAR(v_s[0] + v_s[1] + v_s[2], 0.0f, 1e-4f * (std::abs(v_s[0]) + std::abs(v_s[1]) + 1.0f));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(g.v_quats[4 * sat + k], 0.0f, 1e-4f);
  EXPECT_NE(g.v_sh_dc[3 * sat], 0.0f);
}

TEST(RasterGradients, ColourClampedAtZero) {
  EdgeScene s;
  s.add_context();
  const int i = s.add(32.0, 24.0, 1.5, {0.1, 0.1, 0.1}, 0.8, {-0.2, 0.5, 1.2});
  raster::RenderGradients g;
  s.check(fd_config(), 11, &g);
  EXPECT_EQ(g.v_sh_dc[3 * i], 0.0f);
  EXPECT_NE(g.v_sh_dc[3 * i + 1], 0.0f);
  EXPECT_NE(g.v_sh_dc[3 * i + 2], 0.0f);
}

}  // namespace
}  // namespace splatmap::test
