// Per-Gaussian statistics of a render vs the reference, and RasterConfig::validate.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/raster/raster_check.hpp"

namespace splatmap::test {
namespace {

/// The radius is the semi-major axis of the exact support ellipse: float precision only.
constexpr double kRadiusRelTol = 1e-4;

/// Returns false (checking nothing) if the scene has a pixel with a threshold tie.
bool expect_stats_match(const RasterScene& scene, const raster::RasterConfig& config,
                        const std::string& what) {
  raster::Rasterizer rasterizer(config);
  const raster::RenderView view = make_view(scene, Eigen::Vector3f(0.1f, 0.1f, 0.1f));
  const raster::RenderOutput& out = rasterizer.forward(scene.map, view);
  const RefOutput ref =
      reference_render(RefGaussians::from_map(scene.map), to_ref_view(view), config);
  int ambiguous = 0;
  for (uint8_t a : ref.ambiguous) ambiguous += a;
  if (ambiguous > 0) return false;
  const size_t n = scene.map.size();
  EXPECT_EQ(out.visible.size(), n);
  EXPECT_EQ(out.contribution.size(), n);
  EXPECT_EQ(out.radius_px.size(), n);
  if (out.visible.size() != n || out.contribution.size() != n || out.radius_px.size() != n) {
    return true;
  }
  int visible = 0;
  for (size_t i = 0; i < n; ++i) {
    const std::string id = what + " gaussian " + std::to_string(i);
    EXPECT_EQ(out.visible[i], ref.visible[i]) << id;
    EXPECT_NEAR(out.contribution[i], ref.contribution[i], 1e-4 * std::max(1.0, ref.contribution[i]))
        << id;
    if (ref.radius_px[i] == 0.0) {
      EXPECT_EQ(out.radius_px[i], 0.0f) << id << " is culled";
    } else if (ref.visible[i]) {
      EXPECT_NEAR(out.radius_px[i], ref.radius_px[i], kRadiusRelTol * ref.radius_px[i]) << id;
      ++visible;
    }
  }
  EXPECT_GT(visible, 0) << what;
  return true;
}

TEST(RasterStats, MatchReferenceOnRandomScenes) {
  // Scenes with a pixel where a float implementation may legitimately decide a threshold the
  // other way (RefOutput::ambiguous) are skipped; enough seeds remain.
  int checked = 0;
  for (uint32_t seed = 21; seed <= 40; ++seed) {
    RandomSceneOptions opt;
    opt.num_gaussians = 30;
    opt.min_depth_m = -0.5;  // some Gaussians behind the camera: culled, radius 0
    if (expect_stats_match(make_random_scene(opt, seed), raster::RasterConfig{},
                           "seed " + std::to_string(seed))) {
      ++checked;
    }
  }
  EXPECT_GE(checked, 5);
}

TEST(RasterStats, ContributionIsSumOfAlphaTimesTransmittance) {
  // One Gaussian alone: the contribution is the sum of its alpha over the image (T = 1 before it),
  // which equals the rendered opacity summed over the pixels.
  RandomSceneOptions opt;
  opt.num_gaussians = 1;
  const RasterScene scene = make_random_scene(opt, 25);
  raster::Rasterizer rasterizer(raster::RasterConfig{});
  const raster::RenderOutput& out = rasterizer.forward(scene.map, make_view(scene, {}));
  double sum_alpha = 0.0;
  for (float a : out.alpha) sum_alpha += a;
  ASSERT_GT(sum_alpha, 1.0);
  EXPECT_NEAR(out.contribution[0], sum_alpha, 1e-4 * sum_alpha);
}

TEST(RasterConfig, DefaultsValidate) {
  EXPECT_FALSE(raster::RasterConfig{}.validate().has_value());
}

TEST(RasterConfig, ValidateNamesTheField) {
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
  struct Case {
    const char* field;
    void (*set)(raster::RasterConfig&);
  };
  const Case cases[] = {
      {"near_m", [](raster::RasterConfig& c) { c.near_m = 0.0f; }},
      {"near_m", [](raster::RasterConfig& c) { c.near_m = kNan; }},
      {"low_pass_px2", [](raster::RasterConfig& c) { c.low_pass_px2 = -0.1f; }},
      {"alpha_min", [](raster::RasterConfig& c) { c.alpha_min = -0.01f; }},
      {"alpha_min", [](raster::RasterConfig& c) { c.alpha_min = 1.5f; }},
      {"alpha_max", [](raster::RasterConfig& c) { c.alpha_max = 1.5f; }},
      {"alpha_max", [](raster::RasterConfig& c) { c.alpha_max = kNan; }},
      {"transmittance_min", [](raster::RasterConfig& c) { c.transmittance_min = -0.5f; }},
      {"transmittance_min", [](raster::RasterConfig& c) { c.transmittance_min = 1.5f; }},
  };
  for (const Case& k : cases) {
    raster::RasterConfig c;
    k.set(c);
    const Status s = c.validate();
    ASSERT_TRUE(s.has_value()) << k.field;
    EXPECT_NE(s->detail.find(k.field), std::string::npos) << s->detail;
  }
}

}  // namespace
}  // namespace splatmap::test
