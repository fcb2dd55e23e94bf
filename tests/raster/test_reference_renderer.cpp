// Self-checks of the reference renderer (the oracle) and of the scene generators, on cases whose
// result follows by hand from the definitions in core/raster/rasterizer.hpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tests/support/raster_scenes.hpp"
#include "tests/support/reference_renderer.hpp"

namespace splatmap::test {
namespace {

constexpr double kTol = 1e-12;

/// A Gaussian at camera point p_c (identity pose), isotropic scale, opacity and colour.
GaussianParams gaussian_at(const Eigen::Vector3d& p_c, double scale_m, double opacity,
                           const Eigen::Vector3d& rgb) {
  GaussianParams p;
  p.mean = p_c.cast<float>();
  p.log_scale.setConstant(static_cast<float>(std::log(scale_m)));
  p.opacity_logit = logit(static_cast<float>(opacity));
  for (int c = 0; c < 3; ++c) p.sh_dc[c] = rgb_to_sh_dc(static_cast<float>(rgb[c]));
  return p;
}

struct Fixture {
  GaussianMap map{0};
  RefView view;
  raster::RasterConfig config;
  Fixture() {
    view.camera = centered_camera(33, 25, 40.0);  // centre pixel (16, 12) is the principal point
    view.background = {0.1, 0.2, 0.3};
  }
  RefOutput render(const RefSubset& s = {}) const {
    return reference_render(RefGaussians::from_map(map), view, config, s);
  }
  /// Pixel index of the principal point.
  int center() const { return 12 * 33 + 16; }
};

/// The colour the reference will use for a float-stored colour (sh_dc round trip).
Eigen::Vector3d stored_rgb(const GaussianMap& map, size_t i) {
  Eigen::Vector3d c;
  for (int k = 0; k < 3; ++k) c[k] = 0.5 + double{kShC0} * double{map.sh_dc()[3 * i + k]};
  return c;
}

double stored_opacity(const GaussianMap& map, size_t i) {
  return 1.0 / (1.0 + std::exp(-double{map.opacity_logits()[i]}));
}

TEST(ReferenceRenderer, SingleGaussianAtItsCentre) {
  Fixture f;
  f.map.push_back(gaussian_at({0, 0, 2.0}, 0.05, 0.6, {0.9, 0.4, 0.1}));
  const RefOutput out = f.render();
  const double o = stored_opacity(f.map, 0);
  const Eigen::Vector3d c = stored_rgb(f.map, 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(out.color[3 * f.center() + k], o * c[k] + (1 - o) * f.view.background[k], kTol);
  }
  EXPECT_NEAR(out.depth[f.center()], o * double{f.map.means()[2]}, kTol);
  EXPECT_NEAR(out.alpha[f.center()], o, kTol);
  EXPECT_NEAR(out.final_transmittance[f.center()], 1 - o, kTol);
  EXPECT_EQ(out.visible[0], 1);
}

TEST(ReferenceRenderer, ProjectedCovarianceOfIsotropicGaussian) {
  Fixture f;
  f.map.push_back(gaussian_at({0, 0, 2.0}, 0.05, 0.6, {0.5, 0.5, 0.5}));
  const RefProjected p = reference_project(RefGaussians::from_map(f.map), 0, f.view, f.config);
  ASSERT_TRUE(p.valid);
  const double s = std::exp(double{f.map.log_scales()[0]});
  const double var = std::pow(40.0 * s / 2.0, 2) + double{f.config.low_pass_px2};
  EXPECT_NEAR(p.cov2d(0, 0), var, 1e-9);
  EXPECT_NEAR(p.cov2d(1, 1), var, 1e-9);
  EXPECT_NEAR(p.cov2d(0, 1), 0.0, 1e-9);
  EXPECT_NEAR(p.radius_px, std::sqrt(2 * std::log(p.opacity / f.config.alpha_min) * var), 1e-9);
  EXPECT_NEAR(p.mean2d.x(), 16.0, 1e-12);
}

TEST(ReferenceRenderer, FrontToBackOrderAndTies) {
  for (const bool front_first : {true, false}) {
    Fixture f;
    const GaussianParams red = gaussian_at({0, 0, 1.0}, 0.2, 0.5, {1, 0, 0});
    const GaussianParams blue = gaussian_at({0, 0, 2.0}, 0.4, 0.5, {0, 0, 1});
    f.map.push_back(front_first ? red : blue);
    f.map.push_back(front_first ? blue : red);
    const RefOutput out = f.render();
    // At the centre both alphas are 0.5: C = 0.5 red + 0.25 blue + 0.25 bg.
    EXPECT_NEAR(out.color[3 * f.center() + 0], 0.5 + 0.25 * 0.1, 1e-6);
    EXPECT_NEAR(out.color[3 * f.center() + 2], 0.25 + 0.25 * 0.3, 1e-6);
    EXPECT_NEAR(out.depth[f.center()], 0.5 * 1.0 + 0.25 * 2.0, 1e-6);
  }
  Fixture tie;  // equal depth: the lower index is composited first
  tie.map.push_back(gaussian_at({0, 0, 1.0}, 0.2, 0.5, {0, 1, 0}));
  tie.map.push_back(gaussian_at({0, 0, 1.0}, 0.2, 0.5, {1, 0, 0}));
  const RefOutput out = tie.render();
  EXPECT_NEAR(out.color[3 * tie.center() + 1], 0.5 + 0.25 * 0.2, 1e-6);
  EXPECT_NEAR(out.color[3 * tie.center() + 0], 0.25 + 0.25 * 0.1, 1e-6);
}

TEST(ReferenceRenderer, EarlyTerminationSkipsTheGaussianThatWouldCrossTheBound) {
  Fixture f;
  f.config.transmittance_min = 0.3f;
  f.map.push_back(gaussian_at({0, 0, 1.0}, 0.2, 0.5, {1, 0, 0}));
  f.map.push_back(gaussian_at({0, 0, 2.0}, 0.4, 0.5, {0, 0, 1}));
  const RefOutput out = f.render();
  // After the first T = 0.5; the second would give 0.25 < 0.3, so it is not added.
  EXPECT_NEAR(out.final_transmittance[f.center()], 0.5, 1e-6);
  EXPECT_NEAR(out.color[3 * f.center() + 2], 0.5 * 0.3, 1e-6);
  EXPECT_NEAR(out.depth[f.center()], 0.5, 1e-6);
}

TEST(ReferenceRenderer, AlphaIsClampedAtAlphaMax) {
  Fixture f;
  f.map.push_back(gaussian_at({0, 0, 1.0}, 0.2, 0.999, {1, 1, 1}));
  const RefOutput out = f.render();
  EXPECT_NEAR(out.alpha[f.center()], double{f.config.alpha_max}, 1e-9);
}

TEST(ReferenceRenderer, SupportCutoffAtAlphaMin) {
  Fixture f;
  f.map.push_back(gaussian_at({0, 0, 2.0}, 0.05, 0.8, {1, 1, 1}));
  const RefProjected p = reference_project(RefGaussians::from_map(f.map), 0, f.view, f.config);
  const RefOutput out = f.render();
  int touched = 0, untouched = 0;
  for (int x = 0; x < 33; ++x) {
    const double dx = x - 16.0;
    const double alpha = p.opacity * std::exp(-0.5 * dx * dx * p.conic(0, 0));
    const bool touches = alpha >= f.config.alpha_min;
    EXPECT_EQ(out.final_transmittance[12 * 33 + x] < 1.0, touches) << "x " << x;
    (touches ? touched : untouched)++;
  }
  EXPECT_GT(touched, 2);
  EXPECT_GT(untouched, 2);
}

TEST(ReferenceRenderer, NearPlaneAndOpacityCulling) {
  Fixture f;
  f.map.push_back(gaussian_at({0, 0, 0.009}, 0.01, 0.9, {1, 1, 1}));  // in front of the camera
  f.map.push_back(gaussian_at({0, 0, 2.0}, 0.3, 0.002, {1, 1, 1}));   // o < alpha_min
  f.map.push_back(gaussian_at({0, 0, -1.0}, 0.3, 0.9, {1, 1, 1}));    // behind
  const RefOutput out = f.render();
  for (double t : out.final_transmittance) EXPECT_EQ(t, 1.0);
  for (double r : out.radius_px) EXPECT_EQ(r, 0.0);
}

TEST(ReferenceRenderer, ColourIsClampedAtZero) {
  Fixture f;
  f.view.background.setZero();
  f.map.push_back(gaussian_at({0, 0, 1.0}, 0.2, 0.5, {-0.3, 0.5, 0.5}));
  const RefOutput out = f.render();
  EXPECT_EQ(out.color[3 * f.center()], 0.0);
  EXPECT_GT(out.color[3 * f.center() + 1], 0.2);
}

TEST(ReferenceRenderer, SubsetsLeaveOtherPixelsZeroAndMatchSubMap) {
  const RasterScene scene = make_random_scene({}, 7);
  RefView view{scene.camera, scene.T_c_w, {0.2, 0.3, 0.4}};
  const raster::RasterConfig cfg;
  const RefGaussians g = RefGaussians::from_map(scene.map);
  RefSubset subset;
  subset.pixel_ids = {5, 100, 777, 3000};
  subset.gaussian_ids = {3, 0, 11, 7};
  GaussianMap sub(0);
  for (int i : {0, 3, 7, 11}) sub.push_back(scene.map.get(static_cast<size_t>(i)));
  const RefOutput a = reference_render(g, view, cfg, subset);
  const RefOutput b = reference_render(RefGaussians::from_map(sub), view, cfg);
  for (int pix = 0; pix < 64 * 48; ++pix) {
    const bool in =
        std::find(subset.pixel_ids.begin(), subset.pixel_ids.end(), pix) != subset.pixel_ids.end();
    EXPECT_EQ(a.depth[pix], in ? b.depth[pix] : 0.0);
    EXPECT_EQ(a.color[3 * pix], in ? b.color[3 * pix] : 0.0);
  }
}

TEST(RasterScenes, RoomSceneHasSmallScreenRadiiAndPlausibleDepths) {
  const RasterScene scene = make_room_scene(20000, 640, 480, 3);
  RefView view{scene.camera, scene.T_c_w, {}};
  const RefGaussians g = RefGaussians::from_map(scene.map);
  std::vector<double> radii, depths;
  for (size_t i = 0; i < g.size(); ++i) {
    const RefProjected p = reference_project(g, i, view, raster::RasterConfig{});
    const bool on_screen = p.valid && p.mean2d.x() >= 0 && p.mean2d.x() < 640 &&
                           p.mean2d.y() >= 0 && p.mean2d.y() < 480;
    if (!on_screen) continue;
    radii.push_back(p.radius_px);
    depths.push_back(p.depth_m);
  }
  ASSERT_GT(radii.size(), 3000u);  // a good part of the room is in view
  std::sort(radii.begin(), radii.end());
  std::sort(depths.begin(), depths.end());
  EXPECT_GT(radii[radii.size() / 2], 1.0);
  EXPECT_LT(radii[radii.size() / 2], 4.0);
  EXPECT_GT(depths[depths.size() / 20], 0.5);
  EXPECT_LT(depths[depths.size() * 19 / 20], 5.0);
}

TEST(RasterScenes, Deterministic) {
  const RasterScene a = make_room_scene(500, 160, 120, 9);
  const RasterScene b = make_room_scene(500, 160, 120, 9);
  EXPECT_TRUE(std::equal(a.map.means().begin(), a.map.means().end(), b.map.means().begin()));
  const RasterScene c = make_random_scene({}, 4);
  const RasterScene d = make_random_scene({}, 4);
  EXPECT_TRUE(std::equal(c.map.quats().begin(), c.map.quats().end(), d.map.quats().begin()));
}

}  // namespace
}  // namespace splatmap::test
