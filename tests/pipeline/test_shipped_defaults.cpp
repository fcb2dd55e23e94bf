// What users run: `splatmap run` at the shipped defaults (no config file) on the default source
// (the synthetic room), on it with Kinect-like depth noise, and on the real TUM slice; and the
// same with no optimisation at all (mapping.max_iterations: 0), which must still track every
// frame because the map is right when it is seeded. Offline (every frame tracked) with mapping in
// turn (--sync-mapping), so what is measured does not depend on the machine's load; the mapping
// time budget still applies, as it does for users. So does the final refinement once the source
// ends (mapping.final_refine_*: 20 iterations per keyframe held, at most 10 s): PSNR is of the
// refined map, and what the refinement adds depends on the machine; the floors hold without it.
//
// ATE bounds are about 1.3x what was measured here (2-core machine, numbers in each case) and
// were checked to fail for these deliberate bugs: no constant-velocity prediction, doubled
// predicted velocity, never sampling older keyframes, depth blended across edges when
// downsampling, mapping depth loss off (README, "Shipped-default tests").

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "service/io/file_io.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTumSlice = "tum_fr1_rpy_f200-299";

struct Bounds {
  double max_ate_m;
  double min_psnr_db;  // whole image; 0 = not checked
  int max_lost;
};

/// Runs `splatmap run ARGS --out DIR` (plus --config with `yaml` if not empty) and returns
/// summary.json; fails the test (and returns null) on a non-zero exit.
nlohmann::json run(const std::string& name, const std::string& args, const std::string& yaml = "") {
  const fs::path out = fs::temp_directory_path() / ("splatmap_test_defaults_" + name);
  fs::remove_all(out);
  fs::create_directories(out);
  std::string config;
  if (!yaml.empty()) {
    EXPECT_FALSE(write_file_atomic(out / "config.yaml", yaml));
    config = " --config '" + (out / "config.yaml").string() + "'";
  }
  const auto r = test::run_cli(
      "run " + args + " --sync-mapping --progress-s 0" + config + " --out '" + out.string() + "'",
      true);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (r.exit_code != 0) return nullptr;
  const auto text = read_file_text(out / "summary.json");
  EXPECT_TRUE(text);
  if (!text) return nullptr;
  nlohmann::json s = nlohmann::json::parse(*text);
  fs::remove_all(out);
  return s;
}

void check(const std::string& what, const nlohmann::json& s, const Bounds& b) {
  ASSERT_FALSE(s.is_null()) << what;
  ASSERT_FALSE(s.at("ate").is_null()) << what << ": no ATE (every frame lost?)";
  const double ate = s.at("ate").at("rmse_m").get<double>();
  const double psnr = s.at("psnr_db").is_null() ? 0.0 : s.at("psnr_db").at("all").get<double>();
  const int lost = s.at("lost_frames").get<int>();
  std::printf(
      "%s: ATE %.3f cm (max %.3f cm), PSNR %.2f dB, lost %d, new segments %d, "
      "%.1f frames/s, %.1f iterations per keyframe\n",
      what.c_str(), 100.0 * ate, 100.0 * s.at("ate").at("max_m").get<double>(), psnr, lost,
      s.at("runner").at("new_segments").get<int>(), s.at("fps").get<double>(),
      s.at("mapping_iterations_per_keyframe").at("mean").get<double>());
  EXPECT_LE(ate, b.max_ate_m) << what;
  EXPECT_LE(lost, b.max_lost) << what;
  EXPECT_EQ(s.at("runner").at("new_segments").get<int>(), 0) << what;
  if (b.min_psnr_db > 0.0) {
    EXPECT_GE(psnr, b.min_psnr_db) << what;
  }
}

// PSNR depends on how many optimiser iterations the mapping budget affords on this machine at
// this moment (before the final refinement: 34.1 dB at ~2.6 per keyframe, 26.2 dB with none;
// refined: 0.78 cm, 37.1 dB at 1.0 per keyframe; latest 0.73 cm, 37.4 dB at 1.4 per keyframe
// under ctest -j2 with two niced fuzzers): the floor holds with no iterations;
// the fidelity the iterations reach is checked by the next test, budget-free.
TEST(ShippedDefaults, SyntheticScene) {
  check("synthetic", run("synthetic", "--source synthetic"), {0.0092, 25.0, 0});
}

// The shipped iteration counts (mapping.max_iterations 30) without the time budgets (mapping,
// tracking) and without the (time-limited) final refinement, so the result does not depend on
// the machine: 150 frames, measured 0.16 cm and 40.14 dB with the Adam warm-up of means and
// colours (mapping.lr_warmup_steps 100; 0.133 cm and 39.86 dB without it); never sampling older
// keyframes: 0.31 cm, 38.81 dB (0.188 cm, 38.93 dB before the warm-up), so the bounds bite.
TEST(ShippedDefaults, SyntheticSceneFidelityWithItsIterations) {
  check("synthetic, 150 frames, no mapping budget",
        run("synthetic_nobudget", "--source synthetic --frames 150 --final-refine 0",
            "mapping:\n  budget_ms: 0\ntracking:\n  budget_ms: 0\n"),
        {0.0017, 39.4, 0});
}

// At a fixed 2 iterations per keyframe, budget off: with the budget the noisy scene got 0.6
// iterations per keyframe when a clean CI ran two slow tests side by side (each backtracking step
// also renders a history view) and its ATE depended on that (1.85 cm). Measured 1.25 cm, 33.6 dB
// (latest, after the final refinement: 1.28 cm, 35.9 dB).
TEST(ShippedDefaults, SyntheticSceneWithDepthNoise) {
  check("synthetic --depth-noise",
        run("noise", "--source synthetic --depth-noise",
            "mapping:\n  budget_ms: 0\n  max_iterations: 2\n"),
        {0.0165, 25.0, 0});
}

// Measured 0.50 cm (26.2 dB unrefined); 0.57 cm, 36.8 dB after the final refinement; latest,
// with the tracker's surface-blend model of the seeded map (tracker.hpp): 0.29 cm, 36.1 dB
// (under ctest -j2 with two niced fuzzers; 0.25 cm on a quieter machine; 0.57 cm composited).
TEST(ShippedDefaults, SyntheticSceneWithoutOptimisation) {
  check("synthetic, max_iterations 0",
        run("synthetic_noopt", "--source synthetic", "mapping:\n  max_iterations: 0\n"),
        {0.0040, 0.0, 0});
}

// The memory cap on the default source: 300 frames reach 72k Gaussians uncapped; capped at 30k
// the map is compacted (MASC) again and again, the published map never exceeds the cap, and
// tracking is not lost. Measured (bench_compaction.py, cap 28.9k): ATE 0.70 cm, PSNR 27.9 dB; the
// PSNR floor allows for fewer iterations on a busy machine.
TEST(ShippedDefaults, SyntheticSceneUnderAMemoryCap) {
  const nlohmann::json s =
      run("cap", "--source synthetic", "map_budget:\n  max_gaussians: 30000\n");
  check("synthetic, map_budget.max_gaussians 30000", s, {0.0092, 22.0, 0});
  ASSERT_FALSE(s.is_null());
  EXPECT_LE(s.at("map").at("peak_gaussians").get<int64_t>(), 30000);
  EXPECT_EQ(s.at("map").at("cap_gaussians").get<int64_t>(), 30000);
  EXPECT_GE(s.at("compaction").at("runs").get<int>(), 3);
  EXPECT_EQ(s.at("compaction").at("method").get<std::string>(), "masc");
  EXPECT_GT(s.at("compaction").at("merged_groups").get<int64_t>(), 0);
}

// DynaLite masking on by default (issue 13): the walking person with its ground-truth masks (the
// recording prior) against the same trajectory without the person, all 300 frames (the
// background behind the person's path is only revealed in the second half: a shorter run counts
// never-seen background as residue) at the budgeted iteration count fixed (3 per keyframe, as
// the 250 ms budget affords here), so the comparison does not depend on the machine's load. The
// person leaves no ghost (summary.json masking.ghost: the final map at the estimated poses
// against the person-free scene, inside the person's mask: at most 1 % of its pixels differ by
// more than 0.1) and no drift (ATE within 1.2x of the person-free run); the same run with the
// mask ignored leaves more than twice the residue.
TEST(ShippedDefaults, MovingPersonLeavesNoGhostAndNoDrift) {
  const std::string yaml = "mapping:\n  budget_ms: 0\n  max_iterations: 3\n";
  const nlohmann::json without = run("person_free", "--source synthetic", yaml);
  const nlohmann::json with = run("person", "--source synthetic --moving-object", yaml);
  const nlohmann::json ignored = run("person_ignored", "--source synthetic --moving-object",
                                     yaml + "masking:\n  enabled: false\n");
  check("synthetic, no person", without, {0.0092, 25.0, 0});
  check("synthetic, walking person", with, {0.0092, 0.0, 0});
  ASSERT_FALSE(with.is_null() || without.is_null() || ignored.is_null());
  const double ate = with.at("ate").at("rmse_m").get<double>();
  const double ate_free = without.at("ate").at("rmse_m").get<double>();
  const nlohmann::json& ghost = with.at("masking").at("ghost");
  const nlohmann::json& ghost_ignored = ignored.at("masking").at("ghost");
  ASSERT_FALSE(ghost.is_null() || ghost_ignored.is_null());
  const double residue = ghost.at("ghost_residue").get<double>();
  const double residue_ignored = ghost_ignored.at("ghost_residue").get<double>();
  std::printf(
      "ATE %.3f cm vs %.3f cm without the person (x%.2f); ghost residue %.2f %% of %lld "
      "person pixels (mask ignored: %.2f %%, ATE %.3f cm); masked fraction %.3f\n",
      100 * ate, 100 * ate_free, ate / ate_free, 100 * residue,
      static_cast<long long>(ghost.at("person_pixels").get<int64_t>()), 100 * residue_ignored,
      100 * ignored.at("ate").at("rmse_m").get<double>(),
      with.at("masking").at("mean_masked_fraction").get<double>());
  EXPECT_LE(ate, 1.2 * ate_free);
  EXPECT_GT(ghost.at("person_pixels").get<int64_t>(), 10000);
  EXPECT_LE(residue, 0.01);
  EXPECT_GT(residue_ignored, 2.0 * residue);
}

// The person walks up to the camera until it fills most of the view (--person-approach):
// tracking keeps the static pixels that remain (it takes M'_sem, not the geometric mask) and
// is neither lost nor drifts. The geometric mask's dynamic ratio stays below tau_break here
// (printed): the corrected check flags only what moved between window keyframes.
TEST(ShippedDefaults, PersonFillingTheViewStarvesNothing) {
  const std::string yaml = "mapping:\n  budget_ms: 0\n  max_iterations: 3\n";
  const nlohmann::json walk_up = run("walk_up", "--source synthetic --person-approach", yaml);
  check("synthetic, person walking up to the camera", walk_up, {0.012, 0.0, 0});
  ASSERT_FALSE(walk_up.is_null());
  const nlohmann::json& m = walk_up.at("masking");
  const double peak_prior = m.at("peak_prior_masked_fraction").get<double>();
  std::printf(
      "person masked in up to %.0f %% of a frame; geometric dynamic ratio up to %.2f; "
      "%lld breaker trips; ATE %.3f cm\n",
      100 * peak_prior, m.at("peak_geometric_dynamic_fraction").get<double>(),
      static_cast<long long>(m.at("breaker_trips").get<int64_t>()),
      100 * walk_up.at("ate").at("rmse_m").get<double>());
  EXPECT_GT(peak_prior, 0.75) << "the person no longer fills most of the view";
}

// PSNR over the pixels the sensor saw (not the undistortion border): measured 20.4 dB here at
// ~2.3 iterations per keyframe, 18.3 dB with none, before the final refinement (latest, refined:
// 1.52 cm, 21.0 dB at 1.5 per keyframe; with max_iterations 0: 1.43 cm, 21.1 dB), so the floor
// holds whatever the budgets afford; 16.2 dB when the border was scored (19.5 when it is seeded but
// not scored: that is Pipeline.NothingIsSeededWhereTheSensorSawNothing's to catch).
TEST(ShippedDefaults, TumSlice) {
  SKIP_WITHOUT_DATA(kTumSlice);
  check("TUM slice", run("tum", "--source tum:" + test::data_path(kTumSlice).string()),
        {0.0205, 17.5, 0});
}

// The final refinement once the source ends (mapping.final_refine_*), here a fixed 200
// iterations after budget-free mapping at 3 per keyframe, so the result does not depend on the
// machine: measured 20.27 dB without it, 21.03 with (11 s on both threads); ATE unchanged.
TEST(ShippedDefaults, TumSliceFinalRefinementRaisesFidelity) {
  SKIP_WITHOUT_DATA(kTumSlice);
  const nlohmann::json s =
      run("tum_refined", "--final-refine 200 --source tum:" + test::data_path(kTumSlice).string(),
          "mapping:\n  budget_ms: 0\n  max_iterations: 3\n  final_refine_budget_ms: 0\n");
  check("TUM slice, 3 iterations per keyframe, final refinement 200", s, {0.0205, 20.75, 0});
  ASSERT_FALSE(s.is_null());
  EXPECT_EQ(s.at("final_refine").at("iterations").get<int>(), 200);
}

TEST(ShippedDefaults, TumSliceWithoutOptimisation) {
  SKIP_WITHOUT_DATA(kTumSlice);
  check("TUM slice, max_iterations 0",
        run("tum_noopt", "--source tum:" + test::data_path(kTumSlice).string(),
            "mapping:\n  max_iterations: 0\n"),
        {0.020, 17.5, 0});
}

}  // namespace
}  // namespace splatmap
