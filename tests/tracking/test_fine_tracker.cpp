// Fine tracking (GS-SLAM render-and-compare) on the synthetic room.
//
// Fixture maps are seeded from ground-truth depth with small Gaussians on every pixel (scale
// 0.35 of the pixel spacing). With the larger, strongly overlapping blobs of
// test::seeded_map() (stride 2, scale 0.7) the rasterizer's depth-sorted compositing lets the
// front-most of the overlapping Gaussians win, so rendered depth is ~4-8 cm short on slanted
// surfaces at 160 px and the loss minimum of such a map lies ~1-2 cm / 0.3-0.6 deg from the
// true pose, which hides what the tracker itself does.
// Pose error is the mean reprojection displacement (pixels) of the frame's surface points
// between the true and the estimated pose: what render-and-compare observes. Translation along
// the image plane trades against rotation (most surfaces are ~3 m away) and is weakly observable
// at 160 px, so metric errors are printed, not asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/tracking/fine_tracker.hpp"
#include "service/runtime/thread_pool.hpp"
#include "tests/support/slam_scenes.hpp"

namespace splatmap::test {
namespace {

constexpr int kWidth = 160;  // processing width, px

struct Scene {
  SyntheticSource source = make_synthetic();
  ProcessingConfig processing;
  std::vector<ProcessedFrame> seeds;  // frames the map was seeded from
  ProcessedFrame target;              // frame to track
  GaussianMap map;
};

/// Map seeded from frames at `seed_times` (every pixel, small Gaussians), target at target_t.
Scene make_scene(const std::vector<double>& seed_times, double target_t) {
  Scene s;
  s.processing.width = kWidth;
  DepthSeedingConfig seeding;
  seeding.pixel_stride = 1;
  seeding.scale_factor = 0.35;
  for (size_t i = 0; i < seed_times.size(); ++i) {
    const double t = seed_times[i];
    s.seeds.push_back(synthetic_frame(s.source, SyntheticSource::pose_at(t), t, s.processing));
    s.seeds.back().index = static_cast<int64_t>(i);
    seed_gaussians_from_depth(to_rgbd_frame(s.seeds.back()), *s.seeds.back().T_w_c_gt, seeding,
                              s.seeds.back().index, s.map);
  }
  s.target = synthetic_frame(s.source, SyntheticSource::pose_at(target_t), target_t, s.processing);
  return s;
}

/// Map seeded at t = 0 and 0.2 s, target between them (novel view).
const Scene& two_view_scene() {
  static const Scene scene = make_scene({0.0, 0.2}, 0.1);
  return scene;
}
/// Map seeded at t = 0, target at the same pose (the map is consistent with the frame).
const Scene& self_scene() {
  static const Scene scene = make_scene({0.0}, 0.0);
  return scene;
}

/// True pose moved by `t_m` metres and `r_deg` degrees in the camera frame.
SE3 perturbed(const SE3& T_w_c, double t_m, double r_deg) {
  Vector6d delta;
  delta << Eigen::Vector3d(0.6, 0.0, 0.8) * t_m,
      Eigen::Vector3d(1.0, 1.0, 0.3).normalized() * (r_deg * M_PI / 180.0);
  return T_w_c * SE3::exp(delta);
}

/// Mean image displacement (px) of the frame's valid-depth points between T_true and T_est.
double reprojection_px(const ProcessedFrame& f, const SE3& T_true, const SE3& T_est) {
  const SE3 T_est_true = T_est.inverse() * T_true;
  double sum = 0.0;
  int n = 0;
  for (int v = 0; v < f.height(); ++v) {
    for (int u = 0; u < f.width(); ++u) {
      const float z = f.depth_m.at<float>(v, u);
      if (!(z > 0.0f)) continue;
      const Eigen::Vector3d p = T_est_true * f.camera.backproject(u, v, z);
      sum += (f.camera.project(p) - Eigen::Vector2d(u, v)).norm();
      ++n;
    }
  }
  return sum / n;
}

void print_errors(const char* what, const SE3& T_true, const SE3& T_start, const SE3& T_est,
                  const ProcessedFrame& f) {
  auto t_mm = [&](const SE3& T) { return 1e3 * (T.translation() - T_true.translation()).norm(); };
  auto r_deg = [&](const SE3& T) { return (T_true.inverse() * T).angle() * 180.0 / M_PI; };
  std::printf(
      "[%s] reprojection %.3f -> %.3f px, translation %.2f -> %.2f mm, rotation %.3f ->"
      " %.3f deg\n",
      what, reprojection_px(f, T_true, T_start), reprojection_px(f, T_true, T_est), t_mm(T_start),
      t_mm(T_est), r_deg(T_start), r_deg(T_est));
}

/// Tracking config of the accuracy tests: GS-SLAM's step sizes with more full-resolution
/// iterations (its 3 + 6 move the pose at most ~2 mm / 0.25 deg per axis). Larger steps
/// (5e-4 m / 1e-3 rad) leave the narrow full-resolution basin more often.
FineTrackerConfig accuracy_config() {
  FineTrackerConfig c;
  c.max_iterations = 30;
  return c;
}

FineResult refine(const Scene& s, const FineTrackerConfig& config, const SE3& T_start,
                  double budget_ms = 0.0, int num_threads = 2) {
  ThreadPool pool(num_threads);
  raster::Rasterizer raster(raster::RasterConfig{}, pool);
  FineTracker tracker(config);
  return tracker.refine(raster, s.map, s.target, T_start, budget_ms);
}

TEST(FineTracker, RecoversPerturbedPoseOnConsistentMap) {
  const Scene& s = self_scene();
  const SE3 T_true = *s.target.T_w_c_gt;
  const SE3 T_start = perturbed(T_true, 0.003, 0.15);
  const FineResult r = refine(s, accuracy_config(), T_start);
  print_errors("self", T_true, T_start, r.T_w_c, s.target);
  // Measured 0.43 -> 0.06 px; over 8 random directions of this size the ratio is 0.05 - 0.18.
  EXPECT_LT(reprojection_px(s.target, T_true, r.T_w_c),
            0.5 * reprojection_px(s.target, T_true, T_start));
  EXPECT_LT((T_true.inverse() * r.T_w_c).angle(), 0.5 * (T_true.inverse() * T_start).angle());
  EXPECT_LT(r.loss_final, r.loss_initial);
  EXPECT_EQ(r.iterations, 33);
  EXPECT_GT(r.reliable_gaussians, static_cast<int64_t>(s.map.size() / 2));
  EXPECT_LE(r.reliable_gaussians, static_cast<int64_t>(s.map.size()));
}

TEST(FineTracker, ImprovesPoseOnNovelView) {
  const Scene& s = two_view_scene();
  const SE3 T_true = *s.target.T_w_c_gt;
  const SE3 T_start = perturbed(T_true, 0.01, 0.5);
  const FineResult r = refine(s, accuracy_config(), T_start);
  print_errors("novel view", T_true, T_start, r.T_w_c, s.target);
  // Measured 1.44 -> 0.33 px; over 8 random directions the ratio is 0.35 - 0.74 (this map's own
  // optimum lies ~0.3 px off the true pose).
  EXPECT_LT(reprojection_px(s.target, T_true, r.T_w_c),
            0.6 * reprojection_px(s.target, T_true, T_start));
  EXPECT_LT(r.loss_final, r.loss_initial);
  EXPECT_EQ(r.iterations, 33);
}

TEST(FineTracker, ExcludesFloatersFromTheFullResolutionPhase) {
  Scene s = make_scene({0.0}, 0.0);
  const int64_t surface_size = static_cast<int64_t>(s.map.size());
  // Opaque magenta blobs half-way between the camera and the surface, on an 8 px grid.
  constexpr int kGrid = 8;
  GaussianParams g;
  g.opacity_logit = logit(0.9f);
  g.sh_dc = Eigen::Vector3f(rgb_to_sh_dc(1.0f), rgb_to_sh_dc(0.0f), rgb_to_sh_dc(1.0f));
  g.log_scale.setConstant(std::log(0.01f));
  const SE3 T_true = *s.target.T_w_c_gt;
  for (int v = kGrid / 2; v < s.target.height(); v += kGrid) {
    for (int u = kGrid / 2; u < s.target.width(); u += kGrid) {
      const float z = s.target.depth_m.at<float>(v, u);
      if (!(z > 0.0f)) continue;
      g.mean = (T_true * s.target.camera.backproject(u, v, 0.5 * z)).cast<float>();
      s.map.push_back(g);
    }
  }
  const int64_t floaters = static_cast<int64_t>(s.map.size()) - surface_size;
  ASSERT_GT(floaters, 200);
  const SE3 T_start = perturbed(T_true, 0.003, 0.15);
  const FineResult r = refine(s, accuracy_config(), T_start);
  print_errors("floaters", T_true, T_start, r.T_w_c, s.target);
  EXPECT_GT(r.reliable_gaussians, surface_size / 2);
  EXPECT_LE(r.reliable_gaussians, surface_size);  // no floater is reliable
  EXPECT_LT(reprojection_px(s.target, T_true, r.T_w_c),
            0.5 * reprojection_px(s.target, T_true, T_start));
  EXPECT_LT(r.loss_final, r.loss_initial);
}

TEST(FineTracker, PixelStrideStillConverges) {
  const Scene& s = self_scene();
  const SE3 T_true = *s.target.T_w_c_gt;
  const SE3 T_start = perturbed(T_true, 0.003, 0.15);
  FineTrackerConfig config = accuracy_config();
  config.pixel_stride = 2;
  const FineResult r = refine(s, config, T_start);
  print_errors("stride 2", T_true, T_start, r.T_w_c, s.target);
  EXPECT_LT(reprojection_px(s.target, T_true, r.T_w_c),
            0.5 * reprojection_px(s.target, T_true, T_start));
  EXPECT_LT(r.loss_final, r.loss_initial);
  EXPECT_EQ(r.iterations, 33);
}

TEST(FineTracker, IterationCountsFollowTheConfig) {
  const Scene& s = self_scene();
  const SE3 T_start = perturbed(*s.target.T_w_c_gt, 0.003, 0.15);
  FineTrackerConfig config;  // GS-SLAM defaults: 3 + 6
  FineResult r = refine(s, config, T_start);
  EXPECT_EQ(r.iterations, 9);
  EXPECT_GT(r.reliable_gaussians, 0);

  config.half_res_iterations = 0;
  r = refine(s, config, T_start);
  EXPECT_EQ(r.iterations, 6);
  EXPECT_TRUE(std::isfinite(r.loss_final));

  // No full-resolution phase: the half-resolution result, no reliable-Gaussian selection.
  config.half_res_iterations = 4;
  config.max_iterations = 0;
  r = refine(s, config, T_start);
  EXPECT_EQ(r.iterations, 4);
  EXPECT_EQ(r.reliable_gaussians, 0);
  EXPECT_TRUE(std::isfinite(r.loss_final));
  EXPECT_LE(r.loss_final, r.loss_initial);
  EXPECT_FALSE(r.T_w_c.matrix().isApprox(T_start.matrix(), 1e-12));

  config.half_res_iterations = 0;
  r = refine(s, config, T_start);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(r.T_w_c.matrix() == T_start.matrix());
}

TEST(FineTracker, TinyBudgetRunsAtMostOneIteration) {
  const Scene& s = self_scene();
  const SE3 T_start = perturbed(*s.target.T_w_c_gt, 0.003, 0.15);
  const FineResult tiny = refine(s, accuracy_config(), T_start, 1e-3);
  EXPECT_LE(tiny.iterations, 1);
  // A budget far above the need changes nothing.
  const FineResult ample = refine(s, FineTrackerConfig{}, T_start, 1e7);
  EXPECT_EQ(ample.iterations, 9);
}

TEST(FineTracker, DeterministicAcrossCallsAndThreadCounts) {
  const Scene& s = self_scene();
  const SE3 T_start = perturbed(*s.target.T_w_c_gt, 0.003, 0.15);
  FineTrackerConfig config;
  config.max_iterations = 3;
  raster::Rasterizer raster(raster::RasterConfig{});
  FineTracker tracker(config);
  const FineResult a = tracker.refine(raster, s.map, s.target, T_start, 0.0);
  const FineResult b = tracker.refine(raster, s.map, s.target, T_start, 0.0);  // reused buffers
  const FineResult c = refine(s, config, T_start, 0.0, /*num_threads=*/1);
  for (const FineResult* r : {&b, &c}) {
    EXPECT_TRUE(r->T_w_c.matrix() == a.T_w_c.matrix());
    EXPECT_EQ(r->loss_initial, a.loss_initial);
    EXPECT_EQ(r->loss_final, a.loss_final);
    EXPECT_EQ(r->reliable_gaussians, a.reliable_gaussians);
  }
}

TEST(FineTracker, EmptyMapReturnsTheInitialPose) {
  const Scene& s = self_scene();
  raster::Rasterizer raster(raster::RasterConfig{});
  FineTracker tracker(FineTrackerConfig{});
  const SE3 T_start = *s.target.T_w_c_gt;
  const FineResult r = tracker.refine(raster, GaussianMap(), s.target, T_start, 0.0);
  EXPECT_TRUE(r.T_w_c.matrix() == T_start.matrix());
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.reliable_gaussians, 0);
}

TEST(FineTracker, ValidateNamesTheBadField) {
  EXPECT_FALSE(FineTrackerConfig{}.validate().has_value());
  struct Case {
    const char* field;
    void (*spoil)(FineTrackerConfig&);
  };
  const Case cases[] = {
      {"half_res_iterations", [](FineTrackerConfig& c) { c.half_res_iterations = -1; }},
      {"max_iterations", [](FineTrackerConfig& c) { c.max_iterations = -1; }},
      {"lr_translation_m", [](FineTrackerConfig& c) { c.lr_translation_m = 0.0; }},
      {"lr_rotation_rad", [](FineTrackerConfig& c) { c.lr_rotation_rad = -1e-3; }},
      {"color_weight", [](FineTrackerConfig& c) { c.color_weight = 1.5; }},
      {"outlier_median_factor", [](FineTrackerConfig& c) { c.outlier_median_factor = 0.5; }},
      {"reliable_depth_eps_m", [](FineTrackerConfig& c) { c.reliable_depth_eps_m = 0.0; }},
      {"min_alpha", [](FineTrackerConfig& c) { c.min_alpha = 0.0; }},
      {"pixel_stride", [](FineTrackerConfig& c) { c.pixel_stride = 0; }},
  };
  for (const Case& k : cases) {
    FineTrackerConfig c;
    k.spoil(c);
    const Status st = c.validate();
    ASSERT_TRUE(st.has_value()) << k.field;
    EXPECT_NE(st->detail.find(std::string("tracking.fine.") + k.field), std::string::npos)
        << st->detail;
  }
  FineTrackerConfig nan_lr;
  nan_lr.lr_translation_m = std::nan("");
  EXPECT_TRUE(nan_lr.validate().has_value());
}

}  // namespace
}  // namespace splatmap::test
