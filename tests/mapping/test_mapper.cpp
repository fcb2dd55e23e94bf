// Mapper (GS-SLAM mapping stage) on synthetic keyframes at ground-truth poses, 160 px wide,
// without a time budget (deterministic).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/mapping/map_pruning.hpp"
#include "tests/mapping/mapping_fixtures.hpp"

namespace splatmap::test {
namespace {

TEST(Mapper, FirstKeyframeInitialisesTheMap) {
  Mapper mapper(test_mapper_config(5), test_raster_config());
  const Keyframe kf = trajectory_keyframe(0, 0.0);
  const MappingResult r = mapper.add_keyframe(kf);
  EXPECT_GT(r.added, 1000);
  EXPECT_EQ(r.map_size, static_cast<int64_t>(mapper.map().size()));
  EXPECT_EQ(r.map_size, r.added - r.removed);
  EXPECT_EQ(r.iterations, 5);
  EXPECT_FALSE(mapper.map().validate().has_value());
  ASSERT_EQ(mapper.window().size(), 1u);

  raster::Rasterizer raster(test_raster_config());
  const raster::RenderOutput& render = render_at(raster, mapper.map(), kf.frame, kf.T_w_c);
  // Holes are what tracking and expansion test (opacity 0.5); the surfel grid leaves ~0.9-0.95 at
  // the centre between four seeds by construction (depth_seeding.hpp), and the depth loss no
  // longer inflates opacity (mapping_loss.hpp), so most but not all pixels reach 0.9.
  EXPECT_GT(opaque_fraction(render, kf.frame, 0.5f), 0.995);
  EXPECT_GT(opaque_fraction(render, kf.frame, 0.9f), 0.92);
  EXPECT_GT(render_psnr(render, kf.frame), 25.0);
  // Statistics come from the render of the new keyframe after optimisation.
  int64_t seen = 0;
  for (uint32_t s : mapper.map().stats().times_seen) seen += s > 0;
  EXPECT_GT(seen, r.map_size * 9 / 10);
}

// Every Adam step counts for the Gaussians it moved (the tracker's model blend reads this).
TEST(Mapper, CountsTheOptimiserStepsOfEachGaussian) {
  Mapper mapper(test_mapper_config(7), test_raster_config());
  mapper.add_keyframe(trajectory_keyframe(0, 0.0));
  const std::vector<uint32_t>& steps = mapper.map().stats().optimised_steps;
  ASSERT_EQ(steps.size(), mapper.map().size());
  int64_t all = 0;
  for (const uint32_t s : steps) {
    EXPECT_LE(s, 7u);
    all += s == 7 ? 1 : 0;
  }
  EXPECT_GT(all, static_cast<int64_t>(steps.size()) * 9 / 10);  // one view: all visible
}

TEST(Mapper, OptimisationLowersTheLossAndRaisesPsnr) {
  const Keyframe kf = trajectory_keyframe(0, 0.0);
  raster::Rasterizer raster(test_raster_config());
  Mapper seeded_only(test_mapper_config(0), test_raster_config());
  seeded_only.add_keyframe(kf);
  const double psnr_seeded =
      render_psnr(render_at(raster, seeded_only.map(), kf.frame, kf.T_w_c), kf.frame);

  Mapper mapper(test_mapper_config(30), test_raster_config());
  const MappingResult r = mapper.add_keyframe(kf);
  const double psnr_mapped =
      render_psnr(render_at(raster, mapper.map(), kf.frame, kf.T_w_c), kf.frame);
  std::printf("loss %.4f -> %.4f, PSNR %.2f -> %.2f dB\n", r.loss_first, r.loss_last, psnr_seeded,
              psnr_mapped);
  EXPECT_LT(r.loss_last, 0.6 * r.loss_first);
  EXPECT_GT(psnr_mapped, psnr_seeded + 3.0);
}

TEST(Mapper, ExpansionFillsWhatTheMapDidNotSee) {
  const SE3 T_w_a = SyntheticSource::pose_at(0.0);
  // B looks 0.45 rad to the side of A (about the camera's y axis): a third of B is new.
  const SE3 T_w_b = T_w_a * SE3(so3_exp(Eigen::Vector3d(0.0, 0.45, 0.0)), Eigen::Vector3d::Zero());
  const Keyframe a = make_keyframe(0, T_w_a);
  const Keyframe b = make_keyframe(1, T_w_b);
  Mapper mapper(test_mapper_config(5), test_raster_config());
  mapper.add_keyframe(a);

  raster::Rasterizer raster(test_raster_config());
  const raster::RenderOutput& before = render_at(raster, mapper.map(), b.frame, b.T_w_c);
  std::vector<uint8_t> hole(before.alpha.size());
  for (size_t p = 0; p < hole.size(); ++p) hole[p] = before.alpha[p] < 0.5f;
  const double covered_before = opaque_fraction(before, b.frame, 0.5f);
  ASSERT_LT(covered_before, 0.8) << "B must see a region A did not";

  const MappingResult r = mapper.add_keyframe(b);
  EXPECT_GT(r.added, 200);
  const raster::RenderOutput& after = render_at(raster, mapper.map(), b.frame, b.T_w_c);
  const double hole_filled = opaque_fraction(after, b.frame, 0.5f, &hole);
  std::printf("coverage of B before %.3f, former hole covered after %.3f\n", covered_before,
              hole_filled);
  EXPECT_GT(hole_filled, 0.97);
  EXPECT_GT(opaque_fraction(after, b.frame, 0.5f), 0.98);
}

/// Gaussians of `map` in front of the observed surface of `kf` (one vote suffices).
int64_t floaters_against(const GaussianMap& map, const Keyframe& kf) {
  PruneThresholds t;
  t.free_space_votes = 1;
  t.min_opacity = 0.0f;  // count floaters only
  t.max_scale_m = 1e3f;
  std::vector<uint8_t> keep;
  std::vector<uint32_t> votes;
  return mark_prunable(map, std::deque<Keyframe>{kf}, t, serial(), keep, votes).floaters;
}

TEST(Mapper, PruningRemovesFloatersSeededFromBadDepth) {
  // Keyframe A's depth has a patch 40% too near (a transient object / bad depth): it seeds
  // Gaussians in what B and C observe as free space.
  const Keyframe clean_a = trajectory_keyframe(0, 0.0);
  Keyframe a = trajectory_keyframe(0, 0.0);
  const cv::Rect patch(a.frame.width() / 2 - 12, a.frame.height() / 2 - 12, 24, 24);
  a.frame.depth_m(patch) *= 0.6;
  Mapper mapper(test_mapper_config(5), test_raster_config());
  mapper.add_keyframe(a);
  const int64_t floaters_before = floaters_against(mapper.map(), clean_a);
  ASSERT_GT(floaters_before, 80);

  mapper.add_keyframe(trajectory_keyframe(1, 0.1));                          // one vote: kept
  const MappingResult r = mapper.add_keyframe(trajectory_keyframe(2, 0.2));  // two votes
  const int64_t floaters_after = floaters_against(mapper.map(), clean_a);
  std::printf("floaters %ld -> %ld (removed %ld)\n", static_cast<long>(floaters_before),
              static_cast<long>(floaters_after), static_cast<long>(r.removed));
  EXPECT_GE(r.removed, floaters_before * 9 / 10);
  EXPECT_LT(floaters_after, floaters_before / 20);
}

TEST(Mapper, CompactKeepsMapAndOptimiserInStep) {
  Mapper mapper(test_mapper_config(5), test_raster_config());
  mapper.add_keyframe(trajectory_keyframe(0, 0.0));
  const size_t n = mapper.map().size();
  std::vector<uint8_t> keep(n);
  size_t kept = 0;
  for (size_t i = 0; i < n; ++i) kept += keep[i] = (i % 3 != 0);
  mapper.compact(keep);
  EXPECT_EQ(mapper.map().size(), kept);
  EXPECT_FALSE(mapper.map().validate().has_value());
  // More mapping after compaction: expansion refills, optimiser state covers the new size.
  const MappingResult r = mapper.add_keyframe(trajectory_keyframe(1, 0.2));
  EXPECT_EQ(r.iterations, 5);
  EXPECT_GT(r.added, 0);
  EXPECT_TRUE(std::isfinite(r.loss_last));
  EXPECT_LT(r.loss_last, r.loss_first);
  EXPECT_EQ(mapper.refine(3, 0.0), 3);
  mapper.compact(std::vector<uint8_t>(mapper.map().size(), 1));
  EXPECT_FALSE(mapper.map().validate().has_value());
}

// The final refinement (refine_kept) draws its views from the history as well as the window:
// keyframes that left the window get sharper too, and the window's do not get worse. Measured:
// history +4.3 to +7.1 dB, window +6.6 / +7.0; drawing from the window only, history -1.1 to
// +3.3 dB.
TEST(Mapper, RefineKeptSharpensKeyframesThatLeftTheWindow) {
  MapperConfig config = test_mapper_config(2);
  config.window_size = 2;
  Mapper mapper(config, test_raster_config());
  std::vector<Keyframe> keyframes;
  for (int k = 0; k < 6; ++k) {
    keyframes.push_back(trajectory_keyframe(k, 0.4 * k));
    mapper.add_keyframe(keyframes.back());
  }
  ASSERT_EQ(mapper.window().size(), 2u);
  ASSERT_EQ(mapper.history().size(), 4u);
  EXPECT_EQ(mapper.kept_keyframes(), 6u);
  raster::Rasterizer raster(test_raster_config());
  auto psnr = [&](const Keyframe& kf) {
    return render_psnr(render_at(raster, mapper.map(), kf.frame, kf.T_w_c), kf.frame);
  };
  std::vector<double> before;
  for (const Keyframe& kf : keyframes) before.push_back(psnr(kf));
  EXPECT_EQ(mapper.refine_kept(120, 0.0), 120);
  for (size_t k = 0; k < keyframes.size(); ++k) {
    const double after = psnr(keyframes[k]);
    const bool in_history = k < 4;
    std::printf("keyframe %zu (%s): PSNR %.2f -> %.2f dB\n", k, in_history ? "history" : "window",
                before[k], after);
    if (in_history) {
      EXPECT_GT(after, before[k] + 3.0) << "keyframe " << k;
    } else {
      EXPECT_GT(after, before[k] - 0.3) << "keyframe " << k;
    }
  }
  EXPECT_FALSE(mapper.map().validate().has_value());
  EXPECT_EQ(mapper.refine_kept(10, 1e-3), 0);  // the budget leaves no room for one iteration
}

TEST(Mapper, WindowNeverExceedsItsSize) {
  MapperConfig config = test_mapper_config(2);
  config.window_size = 3;
  Mapper mapper(config, test_raster_config());
  for (int k = 0; k < 5; ++k) {
    mapper.add_keyframe(trajectory_keyframe(k, 0.1 * k));
    ASSERT_LE(mapper.window().size(), 3u);
    EXPECT_EQ(mapper.window().back().id, k);
  }
  EXPECT_EQ(mapper.window().size(), 3u);
  EXPECT_EQ(mapper.window().front().id, 2);
}

TEST(Mapper, DeterministicWithoutBudget) {
  auto run = [] {
    Mapper mapper(test_mapper_config(4), test_raster_config());
    mapper.add_keyframe(trajectory_keyframe(0, 0.0));
    mapper.add_keyframe(trajectory_keyframe(1, 0.2));
    return std::vector<float>(mapper.map().means().begin(), mapper.map().means().end());
  };
  EXPECT_EQ(run(), run());
}

TEST(Mapper, BudgetStopsIterations) {
  MapperConfig config = test_mapper_config(50);
  config.budget_ms = 1e-3;  // already spent by the expansion: no iteration fits
  Mapper mapper(config, test_raster_config());
  const MappingResult r = mapper.add_keyframe(trajectory_keyframe(0, 0.0));
  EXPECT_EQ(r.iterations, 0);
  EXPECT_GT(r.map_size, 0);
  EXPECT_EQ(mapper.refine(2, 0.0), 2);    // <= 0: no limit
  EXPECT_EQ(mapper.refine(50, 1e-3), 0);  // one iteration takes longer than the budget
  EXPECT_EQ(mapper.add_keyframe(trajectory_keyframe(1, 0.2)).iterations, 0);
}

// Keyframe pose refinement (mapping.lr_pose_*): with the map held still (Gaussian rates 0, no
// expansion), a keyframe tracked 3.7 cm and 1.3 deg off moves to a pose where the map renders
// its image better (translation and rotation trade off over this little parallax, so the
// translation is not the measure); the segment's first keyframe stays
// put; with the pose rates at 0 (the default) poses stay tracking's.
TEST(Mapper, PoseRefinementAlignsAnOffsetKeyframeWithTheMap) {
  const SE3 T_w_1 = SyntheticSource::pose_at(0.05);
  Vector6d offset;
  offset << 0.03, -0.015, 0.015, 0.015, -0.015, 0.01;
  const Keyframe second = make_keyframe(1, T_w_1 * SE3::exp(offset), 0.05);
  raster::Rasterizer raster(test_raster_config());
  double psnr_offset = 0.0, psnr_true = 0.0;
  auto run = [&](double lr_m, double lr_rad) {
    MapperConfig config = test_mapper_config(120);
    config.lr_means_m = config.lr_log_scales = config.lr_quats = 0.0;
    config.lr_opacity_logits = config.lr_sh_dc = 0.0;
    config.expand_min_alpha = 0.0;
    config.expand_depth_error_m = config.expand_color_error = 1e3;
    config.seed_missing_depth = false;
    config.lr_pose_m = lr_m;
    config.lr_pose_rad = lr_rad;
    Mapper mapper(config, test_raster_config());
    Keyframe first = trajectory_keyframe(0, 0.0);
    first.starts_segment = true;
    mapper.add_keyframe(first);
    mapper.add_keyframe(second);
    EXPECT_TRUE(mapper.keyframe_pose(0).has_value());
    EXPECT_FALSE(mapper.keyframe_pose(2).has_value());
    const Vector6d e0 = (SyntheticSource::pose_at(0.0).inverse() * *mapper.keyframe_pose(0)).log();
    EXPECT_EQ(e0.norm(), 0.0) << "the segment's first keyframe moved";
    psnr_offset =
        render_psnr(render_at(raster, mapper.map(), second.frame, second.T_w_c), second.frame);
    psnr_true = render_psnr(render_at(raster, mapper.map(), second.frame, T_w_1), second.frame);
    return std::make_pair(
        *mapper.keyframe_pose(1),
        render_psnr(render_at(raster, mapper.map(), second.frame, *mapper.keyframe_pose(1)),
                    second.frame));
  };
  const auto [fixed, psnr_fixed] = run(0.0, 0.0);
  EXPECT_NEAR((second.T_w_c.inverse() * fixed).log().norm(), 0.0, 1e-9);
  const auto [refined, psnr_refined] = run(1e-3, 1e-3);
  const Vector6d e = (T_w_1.inverse() * refined).log();
  std::printf(
      "PSNR at the offset pose %.2f dB, refined %.2f dB, true %.2f dB; rotation error "
      "%.3f -> %.3f deg\n",
      psnr_offset, psnr_refined, psnr_true, offset.tail<3>().norm() * 180 / M_PI,
      e.tail<3>().norm() * 180 / M_PI);
  // Measured: 19.58 -> 19.91 dB (true pose 20.64), rotation 1.34 -> 1.15 deg: a nearby optimum
  // of the L1 mapping loss, not the true pose; a step of the wrong sign makes both worse.
  EXPECT_GT(psnr_refined, psnr_offset + 0.2);
  EXPECT_LT(e.tail<3>().norm(), 0.9 * offset.tail<3>().norm());
}

TEST(MapperConfig, ValidateNamesTheField) {
  EXPECT_FALSE(MapperConfig{}.validate().has_value());
  const struct {
    void (*mutate)(MapperConfig&);
    const char* field;
  } cases[] = {
      {[](MapperConfig& c) { c.window_size = 0; }, "mapping.window_size"},
      {[](MapperConfig& c) { c.max_iterations = -1; }, "mapping.max_iterations"},
      {[](MapperConfig& c) { c.budget_ms = NAN; }, "mapping.budget_ms"},
      {[](MapperConfig& c) { c.pixel_stride = 0; }, "mapping.pixel_stride"},
      {[](MapperConfig& c) { c.color_weight = -1.0; }, "mapping.color_weight"},
      {[](MapperConfig& c) { c.depth_weight = INFINITY; }, "mapping.depth_weight"},
      {[](MapperConfig& c) { c.isotropy_weight = -0.1; }, "mapping.isotropy_weight"},
      {[](MapperConfig& c) { c.lr_means_m = -1e-4; }, "mapping.lr_means_m"},
      {[](MapperConfig& c) { c.lr_log_scales = NAN; }, "mapping.lr_log_scales"},
      {[](MapperConfig& c) { c.lr_quats = -1.0; }, "mapping.lr_quats"},
      {[](MapperConfig& c) { c.lr_opacity_logits = -1.0; }, "mapping.lr_opacity_logits"},
      {[](MapperConfig& c) { c.lr_sh_dc = -1.0; }, "mapping.lr_sh_dc"},
      {[](MapperConfig& c) { c.lr_pose_m = -1.0; }, "mapping.lr_pose_m"},
      {[](MapperConfig& c) { c.lr_warmup_steps = -1; }, "mapping.lr_warmup_steps"},
      {[](MapperConfig& c) { c.lr_pose_rad = NAN; }, "mapping.lr_pose_rad"},
      {[](MapperConfig& c) { c.seed_pixel_stride = 0; }, "mapping.seed_pixel_stride"},
      {[](MapperConfig& c) { c.seed_scale_factor = 0.0; }, "mapping.seed_scale_factor"},
      {[](MapperConfig& c) { c.seed_opacity = 1.0; }, "mapping.seed_opacity"},
      {[](MapperConfig& c) { c.expand_min_alpha = 1.5; }, "mapping.expand_min_alpha"},
      {[](MapperConfig& c) { c.expand_depth_error_m = 0.0; }, "mapping.expand_depth_error_m"},
      {[](MapperConfig& c) { c.expand_color_error = -0.1; }, "mapping.expand_color_error"},
      {[](MapperConfig& c) { c.prune_min_opacity = 0.95; }, "mapping.prune_min_opacity"},
      {[](MapperConfig& c) { c.prune_max_scale_m = -1.0; }, "mapping.prune_max_scale_m"},
      {[](MapperConfig& c) { c.prune_free_space_m = 0.0; }, "mapping.prune_free_space_m"},
      {[](MapperConfig& c) { c.prune_free_space_votes = 0; }, "mapping.prune_free_space_votes"},
  };
  for (const auto& tc : cases) {
    MapperConfig config;
    tc.mutate(config);
    const Status s = config.validate();
    ASSERT_TRUE(s.has_value()) << tc.field;
    EXPECT_NE(s->detail.find(std::string(tc.field) + " must be"), std::string::npos) << s->detail;
  }
}

}  // namespace
}  // namespace splatmap::test
