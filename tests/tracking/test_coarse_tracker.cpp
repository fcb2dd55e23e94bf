// Coarse tracker: frame-to-model Gauss-Newton against (a) an ideal model (the synthetic room's
// exact intensity and depth at the reference pose) and (b) a map seeded from ground-truth depth
// of two other frames, rendered with the rasterizer.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/raster/rasterizer.hpp"
#include "core/tracking/coarse_residuals.hpp"
#include "core/tracking/coarse_tracker.hpp"
#include "core/tracking/model_frame.hpp"
#include "core/tracking/tracker.hpp"
#include "tests/support/slam_scenes.hpp"

namespace splatmap {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr float kModelMinAlpha = 0.5f;  // as TrackerConfig::model_min_alpha
constexpr double kRefTimeS = 0.15;      // reference pose, between the two seeding frames

/// Pose error of `estimate` against `truth`: translation (m) and rotation angle (rad).
struct PoseError {
  double t_m, r_rad;
};
PoseError pose_error(const SE3& truth, const SE3& estimate) {
  const SE3 d = truth.inverse() * estimate;
  return {d.translation().norm(), d.angle()};
}

/// T_w_ref * exp(xi), xi = (translation, axis-angle rotation).
SE3 perturbed(const SE3& T_w_ref, const Eigen::Vector3d& t_m, const Eigen::Vector3d& phi_rad) {
  Vector6d xi;
  xi << t_m, phi_rad;
  return T_w_ref * SE3::exp(xi);
}

/// Three starts 2 cm and 2 degrees away from the truth, along different axes.
std::vector<SE3> perturbed_poses(const SE3& T_w_ref) {
  return {perturbed(T_w_ref, {0.012, -0.008, 0.014},
                    2.0 * kDeg * Eigen::Vector3d(0.3, -1, 0.5).normalized()),
          perturbed(T_w_ref, {-0.02, 0.0, 0.0}, 2.0 * kDeg * Eigen::Vector3d(1, 0, 0)),
          perturbed(T_w_ref, {0.0, 0.01, -0.017}, 2.0 * kDeg * Eigen::Vector3d(0, 0.6, 0.8))};
}

class CoarseTrackerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    source_ = std::make_unique<SyntheticSource>(test::make_synthetic());
    T_w_ref_ = SyntheticSource::pose_at(kRefTimeS);
    // (b) Map seeded from the ground-truth depth at t = 0 and 0.3 s. Smaller Gaussians than
    // test::seeded_map (0.35 instead of 0.7 of the grid spacing): overlapping Gaussians bias the
    // rendered depth D / O towards the camera on slanted surfaces (front-to-back compositing),
    // and that bias, not the tracker, sets the pose error (about 30 mm with 0.7, 6 mm here).
    GaussianMap map;
    DepthSeedingConfig seeding;
    seeding.pixel_stride = 2;
    seeding.scale_factor = 0.35;
    int64_t index = 0;
    for (const double t : {0.0, 0.3}) {
      const ProcessedFrame f = test::synthetic_frame(*source_, SyntheticSource::pose_at(t), t);
      seed_gaussians_from_depth(to_rgbd_frame(f), *f.T_w_c_gt, seeding, index++, map);
      camera_ = f.camera;
    }
    raster::Rasterizer raster(raster::RasterConfig{});
    const raster::RenderView view{camera_, T_w_ref_.inverse(), Eigen::Vector3f::Zero()};
    map_model_ = std::make_unique<ModelFrame>();
    make_model_frame(raster.forward(map, view), camera_, T_w_ref_, kModelMinAlpha, *map_model_);
    // (a) Ideal model: the exact images at the reference pose.
    const ProcessedFrame ref = frame_at(T_w_ref_);
    ideal_model_ = std::make_unique<ModelFrame>();
    ideal_model_->camera = ref.camera;
    ideal_model_->T_w_m = T_w_ref_;
    ideal_model_->gray = ref.gray.clone();
    ideal_model_->depth_m = ref.depth_m.clone();
    ideal_model_->alpha = cv::Mat(ref.depth_m.size(), CV_32FC1, cv::Scalar(1.0f));
  }
  static void TearDownTestSuite() {
    ideal_model_.reset();
    map_model_.reset();
    source_.reset();
  }

  static ProcessedFrame frame_at(const SE3& T_w_c) {
    return test::synthetic_frame(*source_, T_w_c, kRefTimeS);
  }

  static std::unique_ptr<SyntheticSource> source_;
  static std::unique_ptr<ModelFrame> map_model_;
  static std::unique_ptr<ModelFrame> ideal_model_;
  static PinholeCamera camera_;
  static SE3 T_w_ref_;
};

std::unique_ptr<SyntheticSource> CoarseTrackerTest::source_;
std::unique_ptr<ModelFrame> CoarseTrackerTest::map_model_;
std::unique_ptr<ModelFrame> CoarseTrackerTest::ideal_model_;
PinholeCamera CoarseTrackerTest::camera_;
SE3 CoarseTrackerTest::T_w_ref_;

TEST(ModelFrame, GrayDepthAndAlphaFromRender) {
  raster::RenderOutput render;
  render.width = 3;
  render.height = 1;
  render.color = {1.0f, 0.0f, 0.0f, 0.2f, 0.4f, 0.6f, 0.0f, 0.0f, 1.0f};
  render.depth = {1.0f, 0.8f, 0.3f};  // D, not normalised
  render.alpha = {1.0f, 0.5f, 0.4f};
  PinholeCamera camera;
  camera.width = 3;
  camera.height = 1;
  ModelFrame out;
  make_model_frame(render, camera, SE3::identity(), 0.5f, out);
  ASSERT_EQ(out.gray.cols, 3);
  EXPECT_FLOAT_EQ(out.gray.at<float>(0, 0), 0.299f);
  // Colour is composited over black: where the map covers the pixel (opacity >= min_alpha) the
  // intensity is that of the covered part, C / O, so a half-covered map edge is not darker.
  EXPECT_FLOAT_EQ(out.gray.at<float>(0, 1), (0.299f * 0.2f + 0.587f * 0.4f + 0.114f * 0.6f) / 0.5f);
  EXPECT_FLOAT_EQ(out.gray.at<float>(0, 2), 0.114f);  // a hole: as rendered (unused)
  EXPECT_FLOAT_EQ(out.depth_m.at<float>(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(out.depth_m.at<float>(0, 1), 1.6f);  // 0.8 / 0.5, at the threshold
  EXPECT_EQ(out.depth_m.at<float>(0, 2), 0.0f);        // opacity below min_alpha
  EXPECT_FLOAT_EQ(out.alpha.at<float>(0, 2), 0.4f);
}

TEST_F(CoarseTrackerTest, RenderedModelDepthIsCloseToTruth) {
  const ProcessedFrame truth = frame_at(T_w_ref_);
  std::vector<float> err;
  for (int y = 0; y < camera_.height; ++y) {
    for (int x = 0; x < camera_.width; ++x) {
      const float d = map_model_->depth_m.at<float>(y, x);
      const float d_true = truth.depth_m.at<float>(y, x);
      if (d > 0.0f && d_true > 0.0f) err.push_back(std::abs(d - d_true));
    }
  }
  ASSERT_GT(err.size(), static_cast<size_t>(camera_.width * camera_.height * 9 / 10));
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  EXPECT_LT(err[err.size() / 2], 0.005);  // measured 2.3 mm
}

TEST_F(CoarseTrackerTest, IdealModelRecoversPerturbedPoses) {
  CoarseTracker tracker{CoarseTrackerConfig{}};
  for (const SE3& T_w_true : perturbed_poses(T_w_ref_)) {
    const CoarseResult r = tracker.track(frame_at(T_w_true), *ideal_model_, T_w_ref_);
    const PoseError e = pose_error(T_w_true, r.T_w_c);
    std::printf(
        "ideal model, 2 cm + 2 deg start: error %.3f mm %.4f deg, %d iterations, "
        "inliers %.3f\n",
        e.t_m * 1e3, e.r_rad / kDeg, r.iterations, r.inlier_ratio);
    ASSERT_TRUE(r.valid);
    EXPECT_LT(e.t_m, 0.001);  // measured 0.2-0.3 mm
    EXPECT_LT(e.r_rad, 0.02 * kDeg);
    EXPECT_GT(r.inlier_ratio, 0.9);  // the 2 degree shift moves ~5% of the view out of the model
  }
}

TEST_F(CoarseTrackerTest, IdealModelExactStartStaysPut) {
  CoarseTracker tracker{CoarseTrackerConfig{}};
  const CoarseResult r = tracker.track(frame_at(T_w_ref_), *ideal_model_, T_w_ref_);
  const PoseError e = pose_error(T_w_ref_, r.T_w_c);
  ASSERT_TRUE(r.valid);
  EXPECT_LT(e.t_m, 1e-5);
  EXPECT_LT(e.r_rad, 1e-5);
  EXPECT_GT(r.inlier_ratio, 0.99);
  EXPECT_LT(r.rms_geo_m, 1e-4);
  EXPECT_LT(r.rms_photo, 1e-3);
}

TEST_F(CoarseTrackerTest, EachTermAloneConverges) {
  const SE3 T_w_true = perturbed_poses(T_w_ref_)[0];
  const ProcessedFrame frame = frame_at(T_w_true);
  CoarseTrackerConfig geometric;
  geometric.photo_weight = 0.0;
  CoarseTrackerConfig photometric;  // geometric residuals scaled to nothing
  photometric.geo_sigma_m = 1e3;
  photometric.max_iterations_per_level = 12;
  CoarseTracker tracker{CoarseTrackerConfig{}};
  const PoseError eg =
      pose_error(T_w_true, tracker.track(frame, *ideal_model_, T_w_ref_, geometric).T_w_c);
  const PoseError ep =
      pose_error(T_w_true, tracker.track(frame, *ideal_model_, T_w_ref_, photometric).T_w_c);
  std::printf("geometric only: %.3f mm %.4f deg; photometric only: %.3f mm %.4f deg\n",
              eg.t_m * 1e3, eg.r_rad / kDeg, ep.t_m * 1e3, ep.r_rad / kDeg);
  EXPECT_LT(eg.t_m, 0.001);
  EXPECT_LT(eg.r_rad, 0.01 * kDeg);
  EXPECT_LT(ep.t_m, 0.003);
  EXPECT_LT(ep.r_rad, 0.05 * kDeg);
}

TEST_F(CoarseTrackerTest, RasterizedMapRecoversPerturbedPoses) {
  CoarseTracker tracker{CoarseTrackerConfig{}};
  // The model's own optimum: start at the truth.
  const CoarseResult r0 = tracker.track(frame_at(T_w_ref_), *map_model_, T_w_ref_);
  ASSERT_TRUE(r0.valid);
  const PoseError e0 = pose_error(T_w_ref_, r0.T_w_c);
  std::printf(
      "rasterized map, exact start: error %.2f mm %.3f deg, inliers %.3f, rms geo "
      "%.2f mm, rms photo %.4f\n",
      e0.t_m * 1e3, e0.r_rad / kDeg, r0.inlier_ratio, r0.rms_geo_m * 1e3, r0.rms_photo);
  for (const SE3& T_w_true : perturbed_poses(T_w_ref_)) {
    const CoarseResult r = tracker.track(frame_at(T_w_true), *map_model_, T_w_ref_);
    const PoseError e = pose_error(T_w_true, r.T_w_c);
    // Same relative pose error as from the exact start: the basin is wide enough.
    const PoseError basin = pose_error(T_w_ref_.inverse() * r0.T_w_c, T_w_true.inverse() * r.T_w_c);
    std::printf(
        "rasterized map, 2 cm + 2 deg start: error %.2f mm %.3f deg (%.3f mm %.4f deg "
        "from the exact start's), %d iterations, inliers %.3f\n",
        e.t_m * 1e3, e.r_rad / kDeg, basin.t_m * 1e3, basin.r_rad / kDeg, r.iterations,
        r.inlier_ratio);
    ASSERT_TRUE(r.valid);
    EXPECT_LT(e.t_m, 0.010);          // measured 6.2-6.9 mm, set by the map's depth bias
    EXPECT_LT(e.r_rad, 0.15 * kDeg);  // measured 0.07 deg
    EXPECT_LT(basin.t_m, 0.002);
    EXPECT_LT(basin.r_rad, 0.02 * kDeg);
    EXPECT_GT(r.inlier_ratio, 0.8);
  }
}

/// CPU time of the calling thread, ms (less sensitive to a loaded machine than wall time).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

TEST_F(CoarseTrackerTest, TimingAtProcessingResolution) {
  CoarseTracker tracker{CoarseTrackerConfig{}};
  const ProcessedFrame frame = frame_at(perturbed_poses(T_w_ref_)[0]);
  tracker.track(frame, *map_model_, T_w_ref_);  // warm-up: buffers
  constexpr int kRuns = 10;
  double best_wall_ms = 1e9;
  double best_cpu_ms = 1e9;
  int iterations = 0;
  for (int i = 0; i < kRuns; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    iterations = tracker.track(frame, *map_model_, T_w_ref_).iterations;
    best_cpu_ms = std::min(best_cpu_ms, thread_cpu_ms() - c0);
    best_wall_ms = std::min(
        best_wall_ms,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  // Reported, not asserted (CONVENTIONS: no wall-time asserts).
  std::printf(
      "track() %dx%d, %d levels, %d iterations: %.2f ms thread CPU, %.2f ms wall (best "
      "of %d)\n",
      frame.width(), frame.height(), CoarseTrackerConfig{}.pyramid_levels, iterations, best_cpu_ms,
      best_wall_ms, kRuns);
  SUCCEED();
}

TEST_F(CoarseTrackerTest, FullyMaskedFrameIsInvalid) {
  ProcessedFrame frame = frame_at(T_w_ref_);
  frame.weight.setTo(0.0f);
  CoarseTracker tracker{CoarseTrackerConfig{}};
  const SE3 T_w_init = perturbed_poses(T_w_ref_)[0];
  const CoarseResult r = tracker.track(frame, *map_model_, T_w_init);
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.num_inliers, 0);
  EXPECT_EQ(r.inlier_ratio, 0.0);
  const PoseError e = pose_error(T_w_init, r.T_w_c);
  EXPECT_EQ(e.t_m, 0.0);  // the start pose comes back unchanged
}

TEST_F(CoarseTrackerTest, InlierRatioSeparatesMatchingFromUnrelatedFrames) {
  CoarseTracker tracker{CoarseTrackerConfig{}};
  const CoarseResult match = tracker.track(frame_at(T_w_ref_), *map_model_, T_w_ref_);
  // A quarter of the loop away (1.3 m, a different part of the room). Some far views still
  // align partly with the box-shaped room (pose_at(10.0) ends at 0.56 after sliding 0.4 m along
  // the walls), so the photometric RMS is checked too.
  const CoarseResult other =
      tracker.track(frame_at(SyntheticSource::pose_at(5.0)), *map_model_, T_w_ref_);
  // Right pose, wrong depth: every depth 30% too far.
  ProcessedFrame scaled = frame_at(T_w_ref_);
  scaled.depth_m *= 1.3;
  const CoarseResult wrong_depth = tracker.track(scaled, *map_model_, T_w_ref_);
  std::printf(
      "inlier ratio (rms photo): matching %.3f (%.3f), unrelated pose %.3f (%.3f), "
      "depth x1.3 %.3f\n",
      match.inlier_ratio, match.rms_photo, other.inlier_ratio, other.rms_photo,
      wrong_depth.inlier_ratio);
  EXPECT_GT(match.inlier_ratio, 0.8);
  EXPECT_LT(other.inlier_ratio, 0.3);
  EXPECT_GT(other.rms_photo, 3.0 * match.rms_photo);
  EXPECT_LT(wrong_depth.inlier_ratio, 0.3);
}

/// Finite-difference check of the residual Jacobians (coarse::linearize) on a textured plane:
/// cost(xi) = sum w r^2 with Huber off, so d cost / d xi = 2 b. The frame is the model with
/// depth scaled along the rays and intensity offset, so both residuals are non-zero while the
/// projections stay on pixel centres (there the ESM-style mean gradient is the exact one; away
/// from them it is an approximation, so the photometric case is checked at identity only).
TEST(CoarseResiduals, JacobiansMatchFiniteDifferences) {
  const PinholeCamera cam = PinholeCamera{}.scaled(1);  // 320 x 240
  const Eigen::Vector3d n_plane = Eigen::Vector3d(0.2, -0.3, -1.0).normalized();
  const double c_plane = n_plane.z() * 2.0;  // through (0, 0, 2)
  cv::Mat depth(cam.height, cam.width, CV_32FC1), gray(depth.size(), CV_32FC1);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      depth.at<float>(y, x) = static_cast<float>(c_plane / n_plane.dot(cam.backproject(x, y, 1)));
      gray.at<float>(y, x) =
          static_cast<float>(0.5 + 0.2 * std::sin(0.35 * x + 0.1 * y) + 0.1 * std::cos(0.25 * y));
    }
  }
  std::vector<coarse::GeoTexel> geo;
  std::vector<coarse::PhotoTexel> photo;
  coarse::build_model_maps(depth, gray, cam, 0.05f, geo, photo);
  coarse::FramePoints points;
  // Frame points away from the border, so none crosses the model's edge within the steps.
  constexpr int kBorderPx = 20;
  cv::Mat weight(depth.size(), CV_32FC1, cv::Scalar(0.0f));
  weight(cv::Rect(kBorderPx, kBorderPx, cam.width - 2 * kBorderPx, cam.height - 2 * kBorderPx))
      .setTo(1.0f);
  coarse::collect_frame_points(depth * 1.01, gray + 0.02, weight, cam, points);
  const coarse::LevelView view{&points, geo, photo, cam};

  Vector6d small;
  small << 0.002, -0.001, 0.003, 0.001, 0.002, -0.001;
  // Steps in rad or m; 1e-4 moves a projection by about 0.03 px here. The photometric step is
  // kept small (the bilinear interpolant has kinks at pixel centres) and so is its bound (float
  // noise); measured errors: 3e-5, 2e-5, 1.3e-3.
  struct Case {
    const char* name;
    float photo_weight, inv_geo_sigma;
    SE3 T_m_c;
    double step, tolerance;
  };
  for (const Case& c : {Case{"geometric, identity", 0.0f, 100.0f, SE3::identity(), 1e-3, 1e-3},
                        Case{"geometric, offset", 0.0f, 100.0f, SE3::exp(small), 1e-3, 1e-3},
                        Case{"photometric, identity", 1.0f, 1e-3f, SE3::identity(), 1e-4, 5e-3}}) {
    coarse::ResidualParams params;
    params.huber_k = 1e9f;  // weights 1: cost = sum r^2
    params.photo_weight = c.photo_weight;
    params.inv_geo_sigma = c.inv_geo_sigma;
    coarse::NormalEquations eq;
    coarse::linearize(view, c.T_m_c, params, eq);
    ASSERT_GT(eq.num_residuals, 40000) << c.name;
    Vector6d fd;
    for (int k = 0; k < 6; ++k) {
      coarse::NormalEquations plus, minus;
      coarse::linearize(view, SE3::exp(c.step * Vector6d::Unit(k)) * c.T_m_c, params, plus);
      coarse::linearize(view, SE3::exp(-c.step * Vector6d::Unit(k)) * c.T_m_c, params, minus);
      fd[k] = (plus.cost - minus.cost) / (2.0 * c.step);
    }
    const double rel = (fd - 2.0 * eq.b).norm() / (2.0 * eq.b).norm();
    std::printf("%s: |fd - 2b| / |2b| = %.2e\n", c.name, rel);
    EXPECT_LT(rel, c.tolerance) << c.name << "\nfd " << fd.transpose() << "\n2b "
                                << 2 * eq.b.transpose();
  }
}

TEST(CoarseTrackerConfig, ValidateNamesTheField) {
  EXPECT_FALSE(CoarseTrackerConfig{}.validate());
  const auto expect_bad = [](CoarseTrackerConfig c, const std::string& field) {
    const Status s = c.validate();
    ASSERT_TRUE(s) << field;
    EXPECT_EQ(s->code, ErrorCode::kInvalidArgument);
    EXPECT_NE(s->detail.find("tracking.coarse." + field), std::string::npos) << s->detail;
  };
  CoarseTrackerConfig c;
  c.pyramid_levels = 0;
  expect_bad(c, "pyramid_levels");
  c = {};
  c.max_iterations_per_level = 0;
  expect_bad(c, "max_iterations_per_level");
  c = {};
  c.geo_sigma_m = 0.0;
  expect_bad(c, "geo_sigma_m");
  c = {};
  c.photo_sigma = -1.0;
  expect_bad(c, "photo_sigma");
  c = {};
  c.photo_weight = -0.5;
  expect_bad(c, "photo_weight");
  c = {};
  c.huber_k = 0.0;
  expect_bad(c, "huber_k");
  c = {};
  c.max_point_distance_m = 0.0;
  expect_bad(c, "max_point_distance_m");
  c = {};
  c.max_normal_depth_jump_m = std::nan("");
  expect_bad(c, "max_normal_depth_jump_m");
  c = {};
  c.min_gradient = -1.0;
  expect_bad(c, "min_gradient");
  c = {};
  c.convergence_eps = -1.0;
  expect_bad(c, "convergence_eps");
  c = {};
  c.lm_lambda = -1.0;
  expect_bad(c, "lm_lambda");
}

}  // namespace
}  // namespace splatmap

namespace splatmap {
namespace {

// The tracking model is the surface blend while most of its Gaussians are seeds, and
// composited once most took surface_model_max_steps optimiser steps (tracker.hpp).
TEST(TrackingModelBlend, SurfaceWhileMostGaussiansAreSeeds) {
  GaussianMap map;
  for (int i = 0; i < 10; ++i) map.push_back(GaussianParams{});
  EXPECT_EQ(tracking_model_blend(map, {}, 30), raster::Blend::kSurface);
  EXPECT_EQ(tracking_model_blend(map, {}, 0), raster::Blend::kComposite);
  for (int i = 0; i < 6; ++i) map.stats().optimised_steps[i] = 30;
  EXPECT_EQ(tracking_model_blend(map, {}, 30), raster::Blend::kComposite);
  EXPECT_EQ(tracking_model_blend(map, {}, 31), raster::Blend::kSurface);
  const std::vector<int32_t> seeds = {5, 6, 7, 8};
  EXPECT_EQ(tracking_model_blend(map, seeds, 30), raster::Blend::kSurface);
  EXPECT_EQ(tracking_model_blend(GaussianMap{}, {}, 30), raster::Blend::kComposite);
}

}  // namespace
}  // namespace splatmap
