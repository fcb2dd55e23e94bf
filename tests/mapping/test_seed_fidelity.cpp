// A freshly seeded map, before any optimisation, at the shipped defaults (MapperConfig{},
// processing width 320): it must render its own view without holes where depth was valid, with
// depth error close to the sensor's, and stay usable 3 and 10 frames (0.1 and 0.33 s) away, so
// tracking never depends on how many optimiser iterations the CPU could afford.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/tracking/coarse_tracker.hpp"
#include "core/tracking/model_frame.hpp"
#include "core/tracking/tracker.hpp"
#include "tests/mapping/mapping_fixtures.hpp"

namespace splatmap {
namespace {

struct ViewFidelity {
  double coverage = 0.0;        // valid-depth pixels with rendered opacity >= 0.5
  double psnr_db = 0.0;         // colour over valid-depth pixels
  double depth_median_m = 0.0;  // median |D / O - D*| over covered valid-depth pixels
  double depth_p90_m = 0.0;     // its 90th percentile
};

ViewFidelity measure(const raster::RenderOutput& r, const ProcessedFrame& f) {
  ViewFidelity out;
  out.coverage = test::opaque_fraction(r, f, 0.5f);
  out.psnr_db = test::render_psnr(r, f);
  std::vector<float> err;
  for (int y = 0; y < f.height(); ++y) {
    for (int x = 0; x < f.width(); ++x) {
      const size_t p = static_cast<size_t>(y) * f.width() + x;
      const float d = f.depth_m.at<float>(y, x);
      if (!(d > 0.0f) || r.alpha[p] < 0.5f) continue;
      err.push_back(std::abs(r.depth[p] / r.alpha[p] - d));
    }
  }
  if (err.empty()) return out;
  std::sort(err.begin(), err.end());
  out.depth_median_m = err[err.size() / 2];
  out.depth_p90_m = err[err.size() * 9 / 10];
  return out;
}

ProcessedFrame default_frame(double t_s) {
  return test::synthetic_frame(test::mapping_source(), SyntheticSource::pose_at(t_s), t_s,
                               ProcessingConfig{});
}

Keyframe first_keyframe() {
  Keyframe kf;
  kf.frame = default_frame(0.0);
  kf.T_w_c = SyntheticSource::pose_at(0.0);
  return kf;
}

TEST(SeedFidelity, SeededOnlyMapCoversItsViewAndNearbyViews) {
  MapperConfig config;  // shipped defaults, but no optimisation at all
  config.max_iterations = 0;
  Mapper mapper(config, test::test_raster_config());
  mapper.add_keyframe(first_keyframe());
  raster::Rasterizer raster(test::test_raster_config());
  const double kFrameS = 1.0 / 30.0;
  struct Case {
    int frames_away;
    double min_coverage, min_psnr_db, max_depth_median_m, max_depth_p90_m;
  };
  // Measured (320x240, stride 2 surfels, opacity 0.95): coverage 1.000 / 0.981 / 0.927 (the
  // camera reveals unseen surface), PSNR 27.4 / 22.4 / 17.1 dB, depth error median 0.04 mm and
  // p90 0.7-0.8 mm at all three. With centre depth instead of per-pixel depth the p90 was 16 mm,
  // with the old isotropic 0.15x seeds the own-view coverage was far below 1.
  for (const Case c : {Case{0, 0.995, 25.0, 5e-4, 2e-3}, Case{3, 0.97, 20.5, 5e-4, 2e-3},
                       Case{10, 0.90, 15.5, 5e-4, 2e-3}}) {
    const double t = c.frames_away * kFrameS;
    const ProcessedFrame f = default_frame(t);
    const ViewFidelity v =
        measure(test::render_at(raster, mapper.map(), f, SyntheticSource::pose_at(t)), f);
    std::printf(
        "seeded map, %2d frames away: coverage %.4f, PSNR %.2f dB, depth error median "
        "%.2f mm, p90 %.2f mm\n",
        c.frames_away, v.coverage, v.psnr_db, 1e3 * v.depth_median_m, 1e3 * v.depth_p90_m);
    EXPECT_GE(v.coverage, c.min_coverage) << c.frames_away << " frames away";
    EXPECT_GE(v.psnr_db, c.min_psnr_db) << c.frames_away << " frames away";
    EXPECT_LE(v.depth_median_m, c.max_depth_median_m) << c.frames_away << " frames away";
    EXPECT_LE(v.depth_p90_m, c.max_depth_p90_m) << c.frames_away << " frames away";
  }
}

// The optimiser only refines: after the shipped default iterations on two keyframes (budget off,
// so the count does not depend on the machine), the map keeps its depth at a view between them.
// The mapping depth term is what holds it: with colour alone, means, shapes and opacities drift
// to fit the colour and the depth error grows (checked with the depth loss switched off).
TEST(SeedFidelity, OptimisedMapKeepsItsDepth) {
  MapperConfig config;
  config.budget_ms = 0.0;
  Mapper mapper(config, test::test_raster_config());
  mapper.add_keyframe(first_keyframe());
  Keyframe second;
  second.id = 1;
  second.frame = default_frame(0.2);
  second.T_w_c = SyntheticSource::pose_at(0.2);
  mapper.add_keyframe(std::move(second));
  raster::Rasterizer raster(test::test_raster_config());
  const ProcessedFrame f = default_frame(0.1);
  const ViewFidelity v =
      measure(test::render_at(raster, mapper.map(), f, SyntheticSource::pose_at(0.1)), f);
  std::printf(
      "optimised map (%d iterations per keyframe), between its keyframes: coverage %.4f, "
      "PSNR %.2f dB, depth error median %.2f mm, p90 %.2f mm\n",
      config.max_iterations, v.coverage, v.psnr_db, 1e3 * v.depth_median_m, 1e3 * v.depth_p90_m);
  EXPECT_GE(v.coverage, 0.99);
  EXPECT_LE(v.depth_median_m, 1e-3);
  EXPECT_LE(v.depth_p90_m, 5e-3);
}

/// Mean over 40x40 blocks that slope in depth of how far the render's texture is displaced
/// toward the near side of the slope, px: per block, the least-squares d of
/// render(x) = frame(x + d) (linearised), projected on the direction of decreasing depth.
double near_side_shift_px(const raster::RenderOutput& r, const ProcessedFrame& f) {
  constexpr int kBlock = 40;
  double sum = 0.0;
  int blocks = 0;
  const auto at = [](const cv::Mat& m, int x, int y) {
    return static_cast<double>(m.at<float>(y, x));
  };
  for (int by = 0; by + kBlock <= f.height(); by += kBlock) {
    for (int bx = 0; bx + kBlock <= f.width(); bx += kBlock) {
      Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
      Eigen::Vector2d b = Eigen::Vector2d::Zero(), slope = Eigen::Vector2d::Zero();
      for (int y = std::max(by, 1); y < std::min(by + kBlock, f.height() - 1); ++y) {
        for (int x = std::max(bx, 1); x < std::min(bx + kBlock, f.width() - 1); ++x) {
          const size_t p = static_cast<size_t>(y) * f.width() + x;
          if (!(f.depth_m.at<float>(y, x) > 0.0f) || r.alpha[p] < 0.5f) continue;
          const Eigen::Vector2d g(0.5 * (at(f.gray, x + 1, y) - at(f.gray, x - 1, y)),
                                  0.5 * (at(f.gray, x, y + 1) - at(f.gray, x, y - 1)));
          const Eigen::Vector2d dz(0.5 * (at(f.depth_m, x + 1, y) - at(f.depth_m, x - 1, y)),
                                   0.5 * (at(f.depth_m, x, y + 1) - at(f.depth_m, x, y - 1)));
          if (dz.cwiseAbs().maxCoeff() < 0.05) slope += dz;  // not across a depth edge
          const double gray =
              (0.299 * r.color[3 * p] + 0.587 * r.color[3 * p + 1] + 0.114 * r.color[3 * p + 2]) /
              r.alpha[p];
          A += g * g.transpose();
          b += g * (gray - at(f.gray, x, y));
        }
      }
      if (slope.norm() < 1e-3 || A.determinant() <= 0.0) continue;
      sum += -A.ldlt().solve(b).dot(slope.normalized());
      ++blocks;
    }
  }
  return blocks > 0 ? sum / blocks : 0.0;
}

raster::RasterConfig blend_config(raster::Blend blend) {
  raster::RasterConfig c = test::test_raster_config();
  c.blend = blend;
  return c;
}

// Compositing the overlapping seeds of a slanted surface in centre-depth order gives each pixel
// mostly its near-side neighbour: the freshly seeded room renders its own view with the texture
// displaced toward the near side (measured 0.29 px; 0.41 px with seeds on every pixel). The
// surface blend the tracker's model uses weighs them alike (measured -0.04 px).
TEST(SeedFidelity, SurfaceBlendRendersASeededMapWithoutNearSideShift) {
  MapperConfig config;
  config.max_iterations = 0;
  Mapper mapper(config, test::test_raster_config());
  const Keyframe kf = first_keyframe();
  mapper.add_keyframe(first_keyframe());
  raster::Rasterizer composite_raster(blend_config(raster::Blend::kComposite));
  raster::Rasterizer surface_raster(blend_config(raster::Blend::kSurface));
  const double composite = near_side_shift_px(
      test::render_at(composite_raster, mapper.map(), kf.frame, kf.T_w_c), kf.frame);
  const double surface = near_side_shift_px(
      test::render_at(surface_raster, mapper.map(), kf.frame, kf.T_w_c), kf.frame);
  std::printf(
      "seeded map at its own view: texture shift toward the near side %.3f px "
      "(composite), %.3f px (surface)\n",
      composite, surface);
  EXPECT_GT(composite, 0.2);  // the measure sees the distortion
  EXPECT_LT(std::abs(surface), 0.1);
}

// The tracker on the keyframe's own frame, against the map seeded from it (rendered at the true
// pose, as the tracker renders at its prediction), must stay at that pose. With the composited
// model it moved 0.63 mm and rolled 0.3 mrad (the near-side shift above), and every new keyframe
// inherits such an offset: the synthetic trajectory came out 0.66 % short. Measured with the
// surface model: 0.20 / 0.13 mm and 0.09 / 0.10 mrad at 0 / 3 frames away.
TEST(SeedFidelity, TrackingAgainstASeededMapStaysAtTheTruePose) {
  MapperConfig config;
  config.max_iterations = 0;
  Mapper mapper(config, test::test_raster_config());
  mapper.add_keyframe(first_keyframe());
  const TrackerConfig tracking;
  for (const int k : {0, 3}) {
    const double t = k / 30.0;
    const ProcessedFrame f = default_frame(t);
    const SE3 truth = SyntheticSource::pose_at(t);
    for (const raster::Blend blend : {raster::Blend::kComposite, raster::Blend::kSurface}) {
      ModelFrame model;
      raster::Rasterizer raster(blend_config(blend));
      make_model_frame(test::render_at(raster, mapper.map(), f, truth), f.camera, truth,
                       static_cast<float>(tracking.model_min_alpha), model);
      CoarseTracker tracker(tracking.coarse);
      const CoarseResult r = tracker.track(f, model, truth);
      ASSERT_TRUE(r.valid);
      const SE3 err = truth.inverse() * r.T_w_c;
      const bool surface = blend == raster::Blend::kSurface;
      std::printf("%d frames away, %s model: pose error %.3f mm, %.3f mrad\n", k,
                  surface ? "surface" : "composite", 1e3 * err.translation().norm(),
                  1e3 * err.angle());
      if (surface) {
        EXPECT_LT(err.translation().norm(), 0.3e-3) << k << " frames away";
        EXPECT_LT(err.angle(), 0.15e-3) << k << " frames away";
      }
    }
  }
}

TEST(SeedFidelity, SurfelsAreFlatAndFollowTheSurface) {
  MapperConfig config;
  config.max_iterations = 0;
  Mapper mapper(config, test::test_raster_config());
  mapper.add_keyframe(first_keyframe());
  const GaussianMap& map = mapper.map();
  ASSERT_GT(map.size(), 10000u);
  int flat = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    const float* l = &map.log_scales()[3 * i];
    const float lo = std::min({l[0], l[1], l[2]}), hi = std::max({l[0], l[1], l[2]});
    flat += (hi - lo) > std::log(5.0f);  // thickness <= 1/5 of the footprint
  }
  EXPECT_GT(flat, static_cast<int>(0.95 * map.size()));
}

}  // namespace
}  // namespace splatmap
