// Map edits and compaction (core/map/map_edit.hpp, core/compaction/compaction.hpp, the
// mapper's memory cap): edits validate and apply, the optimiser state of untouched Gaussians
// survives bit for bit, every method reaches its target, compacting a fitted map changes its
// render by little (MASC less than random deletion), and the mapper's cap holds.
#include <gtest/gtest.h>

#include <numeric>

#include "core/compaction/compaction.hpp"
#include "core/mapping/gaussian_adam.hpp"
#include "service/runtime/thread_pool.hpp"
#include "tests/mapping/mapping_fixtures.hpp"

namespace splatmap::test {
namespace {

/// A mapper fitted to three keyframes of the synthetic room (160 px, 15 iterations each).
Mapper& fitted_mapper() {
  static Mapper* mapper = [] {
    MapBudgetConfig no_cap;
    no_cap.max_gaussians = 0;
    auto* m = new Mapper(test_mapper_config(15), test_raster_config(), no_cap);
    for (int k = 0; k < 3; ++k) m->add_keyframe(trajectory_keyframe(k, 0.4 * k));
    return m;
  }();
  return *mapper;
}

double mean_psnr(const GaussianMap& map, const std::deque<Keyframe>& window) {
  raster::Rasterizer raster(test_raster_config());
  double total = 0.0;
  for (const Keyframe& kf : window)
    total += render_psnr(render_at(raster, map, kf.frame, kf.T_w_c), kf.frame);
  return total / static_cast<double>(window.size());
}

TEST(MapEdit, ValidatesAndApplies) {
  GaussianMap map;
  for (int i = 0; i < 5; ++i) {
    GaussianParams p;
    p.mean = Eigen::Vector3f(static_cast<float>(i), 0, 0);
    map.push_back(p);
  }
  MapEdit edit;
  edit.keep = {1, 0, 0, 1, 0};
  edit.added.push_back(GaussianParams{});
  edit.group_offsets = {0, 2};
  edit.group_members = {1, 2};
  edit.group_weights = {0.5f, 0.5f};
  EXPECT_FALSE(validate_map_edit(edit, map).has_value());
  MapEdit bad = edit;
  bad.group_members = {1, 3};  // 3 is kept
  EXPECT_TRUE(validate_map_edit(bad, map).has_value());
  bad = edit;
  bad.group_weights = {0.5f, 0.2f};
  EXPECT_TRUE(validate_map_edit(bad, map).has_value());
  const std::vector<int32_t> remap = apply_map_edit(edit, map);
  EXPECT_EQ(remap, (std::vector<int32_t>{0, -1, -1, 1, -1}));
  ASSERT_EQ(map.size(), 3u);  // 0, 3, then the added one; 4 deleted
  EXPECT_EQ(map.means()[3], 3.0f);
  EXPECT_FALSE(map.validate().has_value());
}

TEST(MapEdit, AdamStateOfUntouchedGaussiansSurvivesBitForBit) {
  ThreadPool two(2);
  const GaussianMap& fitted = fitted_mapper().map();
  GaussianMap map_a = fitted, map_b = fitted;
  const size_t n = map_a.size();
  raster::RenderGradients grads;
  grads.v_means.resize(3 * n);
  grads.v_log_scales.resize(3 * n);
  grads.v_quats.resize(4 * n);
  grads.v_opacity_logits.resize(n);
  grads.v_sh_dc.resize(3 * n);
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0.0f, 1e-3f);
  auto fill = [&] {
    for (auto* v : {&grads.v_means, &grads.v_log_scales, &grads.v_quats, &grads.v_opacity_logits,
                    &grads.v_sh_dc}) {
      for (float& x : *v) x = g(rng);
    }
  };
  GaussianAdam adam_a, adam_b;
  adam_a.resize(n);
  adam_b.resize(n);
  const std::vector<uint8_t> all(n, 1);
  const AdamRates rates{1e-3f, 1e-2f, 1e-3f, 1e-2f, 1e-2f};
  for (int s = 0; s < 3; ++s) {
    fill();
    adam_a.step(grads, all, rates, serial(), map_a);
    adam_b.step(grads, all, rates, serial(), map_b);
  }
  CompactionConfig config;
  const MapEdit edit = plan_compaction(map_a, n * 6 / 10, config, two, nullptr);
  apply_map_edit(edit, map_a);
  adam_a.apply_edit(edit);
  ASSERT_EQ(adam_a.size(), map_a.size());
  // One more step with the same gradients on the kept Gaussians: identical results.
  fill();
  raster::RenderGradients grads_a;
  const size_t na = map_a.size();
  grads_a.v_means.assign(3 * na, 0.0f);
  grads_a.v_log_scales.assign(3 * na, 0.0f);
  grads_a.v_quats.assign(4 * na, 0.0f);
  grads_a.v_opacity_logits.assign(na, 0.0f);
  grads_a.v_sh_dc.assign(3 * na, 0.0f);
  std::vector<int32_t> remap(n, -1);
  int32_t next = 0;
  for (size_t i = 0; i < n; ++i) {
    if (edit.keep[i]) remap[i] = next++;
  }
  ASSERT_GT(next, 0);
  for (size_t i = 0; i < n; ++i) {
    if (remap[i] < 0) continue;
    const size_t j = static_cast<size_t>(remap[i]);
    for (int k = 0; k < 3; ++k) {
      grads_a.v_means[3 * j + k] = grads.v_means[3 * i + k];
      grads_a.v_log_scales[3 * j + k] = grads.v_log_scales[3 * i + k];
      grads_a.v_sh_dc[3 * j + k] = grads.v_sh_dc[3 * i + k];
    }
    for (int k = 0; k < 4; ++k) grads_a.v_quats[4 * j + k] = grads.v_quats[4 * i + k];
    grads_a.v_opacity_logits[j] = grads.v_opacity_logits[i];
  }
  adam_a.step(grads_a, std::vector<uint8_t>(na, 1), rates, serial(), map_a);
  adam_b.step(grads, all, rates, serial(), map_b);
  for (size_t i = 0; i < n; ++i) {
    if (remap[i] < 0) continue;
    const size_t j = static_cast<size_t>(remap[i]);
    ASSERT_EQ(adam_a.steps(j), adam_b.steps(i));
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(map_a.means()[3 * j + k], map_b.means()[3 * i + k]) << i;
      ASSERT_EQ(map_a.log_scales()[3 * j + k], map_b.log_scales()[3 * i + k]) << i;
      ASSERT_EQ(map_a.sh_dc()[3 * j + k], map_b.sh_dc()[3 * i + k]) << i;
    }
    for (int k = 0; k < 4; ++k) ASSERT_EQ(map_a.quats()[4 * j + k], map_b.quats()[4 * i + k]) << i;
    ASSERT_EQ(map_a.opacity_logits()[j], map_b.opacity_logits()[i]) << i;
  }
}

TEST(Compaction, EveryMethodReachesItsTarget) {
  ThreadPool two(2);
  const GaussianMap& fitted = fitted_mapper().map();
  const size_t target = fitted.size() * 4 / 10;
  for (CompactionMethod method : {CompactionMethod::kMasc, CompactionMethod::kRandom,
                                  CompactionMethod::kOpacity, CompactionMethod::kKmeans}) {
    CompactionConfig config;
    config.method = method;
    CompactionReport report;
    GaussianMap map = fitted;
    const MapEdit edit = plan_compaction(map, target, config, two, &report);
    ASSERT_FALSE(validate_map_edit(edit, map).has_value()) << compaction_method_name(method);
    apply_map_edit(edit, map);
    EXPECT_LE(map.size(), target) << compaction_method_name(method);
    EXPECT_GT(map.size(), target * 9 / 10) << compaction_method_name(method);
    EXPECT_EQ(report.output, static_cast<int64_t>(map.size()));
    EXPECT_FALSE(map.validate().has_value());
  }
  CompactionConfig none;
  none.method = CompactionMethod::kNone;
  EXPECT_EQ(plan_compaction(fitted, target, none, two, nullptr).added.size(), 0u);
}

TEST(Compaction, TinyMapsAndZeroTargets) {
  ThreadPool two(2);
  for (size_t n = 1; n <= 6; ++n) {
    GaussianMap map;
    for (size_t i = 0; i < n; ++i) {
      GaussianParams p;
      p.mean = Eigen::Vector3f(0.003f * static_cast<float>(i), 0.0f, 0.0f);
      p.log_scale = Eigen::Vector3f::Constant(std::log(0.002f));
      map.push_back(p);
    }
    for (CompactionMethod method : {CompactionMethod::kMasc, CompactionMethod::kRandom,
                                    CompactionMethod::kOpacity, CompactionMethod::kKmeans}) {
      for (size_t target : {size_t{0}, size_t{1}, n / 2}) {
        CompactionConfig config;
        config.method = method;
        GaussianMap m = map;
        const MapEdit edit = plan_compaction(m, target, config, two, nullptr);
        ASSERT_FALSE(validate_map_edit(edit, m).has_value());
        apply_map_edit(edit, m);
        EXPECT_LE(m.size(), target) << n << " " << target;
        EXPECT_FALSE(m.validate().has_value());
      }
    }
  }
}

TEST(Compaction, MascMergesThePairThatContributesLeastFirst) {
  // Two identical pairs of overlapping discs far apart; one pair never contributed to a render.
  GaussianMap map;
  for (int pair = 0; pair < 2; ++pair) {
    for (int k = 0; k < 2; ++k) {
      GaussianParams p;
      p.mean = Eigen::Vector3f(1.0f * pair + 0.002f * k, 0.0f, 0.0f);
      p.log_scale = Eigen::Vector3f(std::log(0.01f), std::log(0.01f), std::log(0.001f));
      p.opacity_logit = logit(0.9f);
      map.push_back(p);
      map.stats().times_seen.back() = 10;
      map.stats().contribution_sum.back() = pair == 1 ? 0.0f : 50.0f;
    }
  }
  CompactionConfig config;
  config.knn = 1;
  const MapEdit edit = plan_compaction(map, 3, config, serial(), nullptr);
  ASSERT_EQ(edit.added.size(), 1u);
  EXPECT_EQ(edit.keep, (std::vector<uint8_t>{1, 1, 0, 0}));  // the unseen pair merged
  config.importance_weight = 0.0;  // without the weighting the pairs tie: the first edge wins
  EXPECT_EQ(plan_compaction(map, 3, config, serial(), nullptr).keep,
            (std::vector<uint8_t>{0, 0, 1, 1}));
}

TEST(Compaction, AFittedMapRendersAlmostTheSameAfterMasc) {
  ThreadPool two(2);
  Mapper& mapper = fitted_mapper();
  const double before = mean_psnr(mapper.map(), mapper.window());
  std::map<std::string, double> psnr;
  for (CompactionMethod method : {CompactionMethod::kMasc, CompactionMethod::kRandom,
                                  CompactionMethod::kOpacity, CompactionMethod::kKmeans}) {
    CompactionConfig config;
    config.method = method;
    GaussianMap map = mapper.map();
    apply_map_edit(plan_compaction(map, map.size() * 6 / 10, config, two, nullptr), map);
    psnr[std::string(compaction_method_name(method))] = mean_psnr(map, mapper.window());
  }
  for (const auto& [name, p] : psnr) {
    std::printf("  %-8s %.2f dB (uncompacted %.2f)\n", name.c_str(), p, before);
  }
  // Measured: 34.46 -> masc 31.39, kmeans 29.0, opacity 19.3, random 18.4 dB. This map has one
  // surfel per 2 x 2 pixels and little overlap (three keyframes), so 40 % fewer Gaussians must
  // lose detail; redundant maps lose less (bench_compaction.py).
  EXPECT_GT(psnr["masc"], before - 4.0);
  EXPECT_GT(psnr["masc"], psnr["kmeans"]);
  // One compaction of the pipeline (high water 0.9 -> low water 0.7 of the cap: 78 % kept):
  // measured 34.46 -> 33.11 dB.
  GaussianMap map = mapper.map();
  apply_map_edit(plan_compaction(map, map.size() * 7 / 9, CompactionConfig{}, two, nullptr), map);
  const double one_step = mean_psnr(map, mapper.window());
  std::printf("  masc to 7/9: %.2f dB\n", one_step);
  EXPECT_GT(one_step, before - 2.0);
  EXPECT_GT(psnr["masc"], psnr["random"]);
  EXPECT_GT(psnr["masc"], psnr["opacity"]);
}

TEST(MapperBudget, TheCapHoldsAndCompactionRuns) {
  MapBudgetConfig budget;
  budget.max_gaussians = 6000;  // the first keyframe seeds ~4800, later ones add less
  Mapper mapper(test_mapper_config(3), test_raster_config(), budget);
  int compactions = 0;
  for (int k = 0; k < 10; ++k) {
    const MappingResult r = mapper.add_keyframe(trajectory_keyframe(k, 0.3 * k));
    EXPECT_LE(r.peak_size, budget.max_gaussians) << "keyframe " << k;
    EXPECT_LE(r.map_size, budget.max_gaussians) << "keyframe " << k;
    EXPECT_EQ(r.cap, budget.max_gaussians);
    for (const CompactionRun& c : r.compactions) {
      ++compactions;
      EXPECT_GT(c.report.input, c.report.output);
      EXPECT_GT(c.loss_before, 0.0);
    }
  }
  EXPECT_GE(compactions, 1);
}

TEST(MapperBudget, WithoutCompactionExpansionIsThrottled) {
  MapBudgetConfig budget;
  budget.max_gaussians = 3000;  // the first keyframe alone seeds ~4800
  CompactionConfig none;
  none.method = CompactionMethod::kNone;
  Mapper mapper(test_mapper_config(0), test_raster_config(), budget, none);
  const MappingResult r = mapper.add_keyframe(trajectory_keyframe(0, 0.0));
  EXPECT_GT(r.throttled, 0);
  EXPECT_LE(r.peak_size, 3000);
  EXPECT_TRUE(r.compactions.empty());
  // Throttling keeps an evenly spread subset: the seeds still cover the whole image.
  raster::Rasterizer raster(test_raster_config());
  const Keyframe kf = trajectory_keyframe(0, 0.0);
  const raster::RenderOutput& render = render_at(raster, mapper.map(), kf.frame, kf.T_w_c);
  const int h = kf.frame.height();
  double top = 0.0, bottom = 0.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < kf.frame.width(); ++x) {
      (y < h / 2 ? top : bottom) += render.alpha[static_cast<size_t>(y) * kf.frame.width() + x];
    }
  }
  EXPECT_GT(bottom, 0.5 * top);
}

TEST(MapperBudget, AByteCapBecomesAGaussianCap) {
  MapBudgetConfig budget;
  budget.max_gaussians = 0;
  budget.max_bytes = 8 << 20;
  Mapper mapper(test_mapper_config(2), test_raster_config(), budget);
  for (int k = 0; k < 6; ++k) {
    const MappingResult r = mapper.add_keyframe(trajectory_keyframe(k, 0.3 * k));
    EXPECT_GT(r.cap, 0);
    EXPECT_LE(r.memory.total(), budget.max_bytes) << "keyframe " << k;
  }
}

}  // namespace
}  // namespace splatmap::test
