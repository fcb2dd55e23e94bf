// Each mask reaches the stage meant for it (dynamic_masks.hpp): expansion takes M_expand, the
// mapping loss M_map (not the prior that tracking takes), the backtracking views their M_back
// and add their gradients to the step; SlamPipeline gives tracking the dilated prior; on the
// moving-person sequence masking keeps the person out of the map and a run that ignores the
// mask does not.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/pipeline/slam_pipeline.hpp"
#include "tests/mapping/mapping_fixtures.hpp"
#include "tests/pipeline/pipeline_fixture.hpp"
#include "tests/support/pooled_pipeline.hpp"

namespace splatmap::test {
namespace {

const cv::Rect kBox(60, 40, 24, 20);  // at the 160 x 120 mapping size

Eigen::Vector3d mean_of(const GaussianMap& map, size_t i) {
  const std::span<const float> m = map.means();
  return {m[3 * i], m[3 * i + 1], m[3 * i + 2]};
}

/// Gaussians created at keyframe `id` whose centre projects into `rect` of `kf`.
int64_t seeded_in(const GaussianMap& map, int64_t id, const Keyframe& kf, const cv::Rect& rect) {
  const SE3 T_c_w = kf.T_w_c.inverse();
  int64_t n = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    if (map.stats().created_frame[i] != id) continue;
    const Eigen::Vector3d p = T_c_w * mean_of(map, i);
    if (p.z() <= 0.0) continue;
    const Eigen::Vector2d uv = kf.frame.camera.project(p);
    n += rect.contains(cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())));
  }
  return n;
}

/// Keyframe 1 at keyframe 0's pose with a red box 1 m in front of the room over kBox.
Keyframe keyframe_with_box(const Keyframe& base) {
  Keyframe kf = base;
  kf.frame = base.frame.clone();
  kf.id = 1;
  kf.frame.index = 1;
  cv::Mat d = kf.frame.depth_m(kBox);
  d -= 1.0;
  kf.frame.rgb(kBox).setTo(cv::Scalar(1.0, 0.0, 0.0));
  return kf;
}

TEST(MaskingStages, ExpansionDoesNotSeedWhatTheGeometricMaskFlags) {
  const Keyframe a = trajectory_keyframe(0, 0.0);
  for (const bool geometric : {true, false}) {
    MaskingConfig masking;
    masking.geometric = geometric;
    Mapper mapper(test_mapper_config(2), test_raster_config(), {}, {}, masking);
    mapper.add_keyframe(a);
    const Keyframe b = keyframe_with_box(a);
    const MappingResult r = mapper.add_keyframe(b);
    const int64_t in_box = seeded_in(mapper.map(), 1, b, kBox);
    std::printf("geometric %d: %lld seeded in the box, masked fraction %.3f\n", geometric,
                static_cast<long long>(in_box), r.masked_fraction);
    if (geometric) {
      EXPECT_EQ(in_box, 0);
      EXPECT_GT(r.geometric_dynamic_fraction, 0.9 * kBox.area() / (160.0 * 120.0));
    } else {
      EXPECT_GT(in_box, kBox.area() / 8);  // the seeding grid is every 2nd pixel
    }
  }
}

TEST(MaskingStages, TheMappingLossTakesMMapNotThePrior) {
  // The box is painted red at the room's depth (geometrically consistent) over pixels that the
  // tracking render saw thinly: M_map (visibility) drops them, the prior keeps them. A mapper
  // whose loss took the prior would paint the room red there.
  const Keyframe a = trajectory_keyframe(0, 0.0);
  MapperConfig config = test_mapper_config(20);
  config.expand_color_error = 10.0;  // colour alone never seeds: only the loss could paint it
  for (const bool visibility : {true, false}) {
    MaskingConfig masking;
    masking.visibility = visibility;
    Mapper mapper(config, test_raster_config(), {}, {}, masking);
    mapper.add_keyframe(a);
    Keyframe b = a;
    b.frame = a.frame.clone();
    b.id = 1;
    b.frame.rgb(kBox).setTo(cv::Scalar(1.0, 0.0, 0.0));
    b.visibility = cv::Mat::ones(b.frame.rgb.size(), CV_32FC1);
    b.visibility(kBox).setTo(0.05f);
    mapper.add_keyframe(b);
    raster::Rasterizer raster(test_raster_config());
    const raster::RenderOutput& r = render_at(raster, mapper.map(), a.frame, a.T_w_c);
    double red = 0.0;
    for (int y = kBox.y; y < kBox.y + kBox.height; ++y) {
      for (int x = kBox.x; x < kBox.x + kBox.width; ++x) {
        const float* c = &r.color[3 * static_cast<size_t>(y * 160 + x)];
        red += c[0] - 0.5 * (c[1] + c[2]);
      }
    }
    red /= kBox.area();
    const cv::Scalar room = cv::mean(a.frame.rgb(kBox));
    const double room_red = room[0] - 0.5 * (room[1] + room[2]);
    std::printf("visibility %d: redness in the box %.3f (room %.3f)\n", visibility, red, room_red);
    if (visibility) {
      EXPECT_LT(std::abs(red - room_red), 0.01);  // measured 0.001
    } else {
      EXPECT_GT(red - room_red, 0.02);  // measured 0.047
    }
  }
}

TEST(MaskingStages, BacktrackingViewsReachGaussiansOutsideTheWindow) {
  // Window of one: keyframe A leaves it for the history when B, looking away, arrives. A's
  // Gaussians that B does not see change under refine() only through backtracking.
  const Keyframe a = trajectory_keyframe(0, 0.0);
  const Keyframe b_base =
      make_keyframe(1, a.T_w_c * SE3::exp((Vector6d() << 0, 0, 0, 0, 1.6, 0).finished()));
  for (const int k : {4, 0}) {
    MaskingConfig masking;
    masking.backtrack_keyframes = k;
    MapperConfig config = test_mapper_config(0);
    config.window_size = 1;
    Mapper mapper(config, test_raster_config(), {}, {}, masking);
    mapper.add_keyframe(a);
    mapper.add_keyframe(b_base);
    ASSERT_EQ(mapper.history().size(), 1u);
    raster::Rasterizer raster(test_raster_config());
    const std::vector<uint8_t> seen_by_b =
        render_at(raster, mapper.map(), b_base.frame, b_base.T_w_c).visible;
    const GaussianMap before = mapper.map();
    mapper.refine(6, 0.0);
    ASSERT_EQ(mapper.map().size(), before.size());
    int64_t only_a = 0, changed = 0;
    for (size_t i = 0; i < before.size(); ++i) {
      if (before.stats().created_frame[i] != 0 || seen_by_b[i]) continue;
      ++only_a;
      changed += (mean_of(mapper.map(), i) - mean_of(before, i)).norm() > 0.0 ||
                 mapper.map().opacity_logits()[i] != before.opacity_logits()[i];
    }
    std::printf("backtrack %d: %lld of %lld Gaussians only A sees changed\n", k,
                static_cast<long long>(changed), static_cast<long long>(only_a));
    ASSERT_GT(only_a, 1000);
    if (k > 0) {
      EXPECT_GT(changed, only_a / 2);
    } else {
      EXPECT_EQ(changed, 0);
    }
  }
}

/// Moving-person frames through the pipeline at the test config with `masking`.
struct PersonRun {
  int64_t in_person_max = 0;  // most Gaussians inside the person's box after any keyframe
  double ate_rmse_m = 0.0;
  double prior_masked = 0.0;
};

PersonRun run_person(const MaskingConfig& masking, int frames) {
  SyntheticConfig sc;
  sc.moving_object = true;
  sc.num_frames = frames;
  SyntheticSource source(sc);
  PipelineConfig config = fast_pipeline_config();
  config.masking = masking;
  test::PooledPipeline pipeline(config);
  const synthetic::SceneBox& box = source.scene().person;
  PersonRun run;
  RgbdFrame f;
  std::optional<SE3> T_w0;  // ground-truth world <- map frame (the first camera)
  double se = 0.0;
  int n = 0;
  while (source.next(f).status == ReadStatus::kFrame) {
    const FrameResult r = pipeline.process(f);
    if (!T_w0) T_w0 = *f.T_w_c_gt;
    run.prior_masked += r.masked_fraction / frames;
    if (r.state == TrackingState::kTracking) {
      se += ((*T_w0 * r.T_w_c).translation() - f.T_w_c_gt->translation()).squaredNorm();
      ++n;
    }
    if (!r.is_keyframe) continue;
    const auto map = pipeline.map_snapshot();
    const Eigen::Vector3d c = source.person_center_at(f.t_s);
    const Eigen::Matrix3d R = box.rotation();
    int64_t inside = 0;
    for (size_t i = 0; i < map->size(); ++i) {
      const Eigen::Vector3d p_b = R.transpose() * (*T_w0 * mean_of(*map, i) - c);
      inside += (p_b.array().abs() < box.half_m.array() + 0.05).all();
    }
    run.in_person_max = std::max(run.in_person_max, inside);
  }
  run.ate_rmse_m = n > 0 ? std::sqrt(se / n) : 1e9;  // unaligned: both start at the same pose
  return run;
}

TEST(MaskingStages, MaskedPersonStaysOutOfTheMapAndIgnoringTheMaskDoesNot) {
  MaskingConfig on;
  MaskingConfig off;
  off.enabled = false;
  const PersonRun masked = run_person(on, 90);
  const PersonRun ignored = run_person(off, 90);
  std::printf("in the person's box: masked %lld, mask ignored %lld; ATE %.2f / %.2f cm\n",
              static_cast<long long>(masked.in_person_max),
              static_cast<long long>(ignored.in_person_max), 100 * masked.ate_rmse_m,
              100 * ignored.ate_rmse_m);
  EXPECT_GT(masked.prior_masked, 0.01);
  EXPECT_EQ(ignored.prior_masked, 0.0);
  EXPECT_LT(masked.in_person_max, 50);
  EXPECT_GT(ignored.in_person_max, 300);
  EXPECT_LT(masked.ate_rmse_m, 0.02);
}

TEST(MaskingStages, PipelineGivesTrackingTheDilatedPriorAndKeepsTheGroundTruthForIou) {
  SyntheticConfig sc;
  sc.moving_object = true;
  SyntheticSource source(sc);
  RgbdFrame f;
  while (source.next(f).status == ReadStatus::kFrame && cv::countNonZero(f.mask) < 5000) {
  }
  ASSERT_GE(cv::countNonZero(f.mask), 5000);  // the person is well in view
  auto dynamic = [](const cv::Mat& m) { return cv::countNonZero(m < 0.5f); };
  PipelineConfig config = fast_pipeline_config();
  config.masking.dilation_px = 0;
  int raw = 0;
  {
    test::PooledPipeline p(config);
    p.track(f);
    raw = dynamic(p.last_frame().weight);
    EXPECT_GT(raw, 50);
    EXPECT_TRUE(p.last_frame().reference_mask.empty());  // the prior is the recording
  }
  config.masking.dilation_px = 3;
  {
    test::PooledPipeline p(config);
    const FrameResult r = p.track(f);
    EXPECT_GT(dynamic(p.last_frame().weight), raw + 50);
    EXPECT_NEAR(r.masked_fraction, dynamic(p.last_frame().weight) / (160.0 * 120.0), 1e-6);
  }
  config.masking.semantic = "none";
  {
    test::PooledPipeline p(config);
    const FrameResult r = p.track(f);
    EXPECT_EQ(dynamic(p.last_frame().weight), 0);
    EXPECT_EQ(dynamic(p.last_frame().reference_mask), raw);
    EXPECT_EQ(r.prior_iou, 0.0);  // an empty prior against the person
  }
}

}  // namespace
}  // namespace splatmap::test
