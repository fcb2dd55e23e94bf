// Runs the built `splatmap eval ...` (path from SPLATMAP_CLI) on the shared data.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/cli_runner.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap {
namespace {

constexpr char kTrajDir[] = "evo_tum_trajectories";
constexpr char kRgbdDir[] = "o3d_icl_livingroom_synth5";

using test::run_cli;
using test::RunResult;

std::string quoted(const std::string& rel) { return "'" + test::data_path(rel).string() + "'"; }

std::string traj(const std::string& name) { return quoted(std::string(kTrajDir) + "/" + name); }

TEST(EvalCli, AteJsonReproducesEvo) {
  SKIP_WITHOUT_DATA(kTrajDir);
  const RunResult r = run_cli("eval ate --json " + traj("freiburg1_xyz-groundtruth.txt") + " " +
                              traj("freiburg1_xyz-rgbdslam.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);  // throws (fails) unless one object
  EXPECT_NEAR(j.at("rmse").get<double>(), 0.013473, 1e-5);
  EXPECT_NEAR(j.at("mean").get<double>(), 0.012029, 1e-5);
  EXPECT_NEAR(j.at("max").get<double>(), 0.034727, 1e-5);
  for (const char* key : {"median", "min", "std"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.at("count").get<int>(), 786);
}

TEST(EvalCli, AteTextHasOneFigurePerLine) {
  SKIP_WITHOUT_DATA(kTrajDir);
  const RunResult r =
      run_cli("eval ate " + traj("fr2_desk_groundtruth.txt") + " " + traj("fr2_desk_ORB.txt"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("rmse           0.008146 m\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("count          2225\n"), std::string::npos) << r.output;
}

TEST(EvalCli, MissingFileExitsWithTwoAndNamesIt) {
  SKIP_WITHOUT_DATA(kTrajDir);
  const RunResult r = run_cli("eval ate --json " + traj("freiburg1_xyz-groundtruth.txt") +
                                  " /nonexistent/does_not_exist.txt",
                              true);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("does_not_exist.txt"), std::string::npos) << r.output;
}

TEST(EvalCli, TooFewMatchesExitsWithTwo) {
  SKIP_WITHOUT_DATA(kTrajDir);
  // fr2 desk against fr1 xyz ground truth: no stamps in common.
  const RunResult r = run_cli(
      "eval ate " + traj("freiburg1_xyz-groundtruth.txt") + " " + traj("fr2_desk_ORB.txt"), true);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("fr2_desk_ORB.txt"), std::string::npos) << r.output;
}

TEST(EvalCli, RpeJsonHasItsKeys) {
  SKIP_WITHOUT_DATA(kTrajDir);
  const RunResult r =
      run_cli("eval rpe --json --delta 1.0 " + traj("freiburg1_xyz-groundtruth.txt") + " " +
              traj("freiburg1_xyz-rgbdslam.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  for (const char* key : {"trans_rmse", "trans_mean", "trans_median", "trans_max", "rot_rmse_deg",
                          "rot_mean_deg", "rot_median_deg", "rot_max_deg"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_GT(j.at(key).get<double>(), 0.0) << key;
  }
  EXPECT_GT(j.at("count").get<int>(), 700);
  EXPECT_LE(j.at("trans_median").get<double>(), j.at("trans_max").get<double>());
}

TEST(EvalCli, ImageMetricsOnRealFrames) {
  SKIP_WITHOUT_DATA(kRgbdDir);
  const std::string a = quoted(std::string(kRgbdDir) + "/rgb/0.000000.jpg");
  const std::string b = quoted(std::string(kRgbdDir) + "/rgb/0.033333.jpg");
  const std::string depth = quoted(std::string(kRgbdDir) + "/depth/0.000000.png");
  const RunResult same = run_cli("eval image --json " + a + " " + a);
  ASSERT_EQ(same.exit_code, 0) << same.output;
  const nlohmann::json js = nlohmann::json::parse(same.output);
  EXPECT_TRUE(js.at("psnr").is_null());  // +inf has no JSON spelling
  EXPECT_NEAR(js.at("ssim").get<double>(), 1.0, 1e-12);
  const RunResult diff = run_cli("eval image --json --depth " + depth + " " + a + " " + b);
  ASSERT_EQ(diff.exit_code, 0) << diff.output;
  const nlohmann::json jd = nlohmann::json::parse(diff.output);
  EXPECT_GT(jd.at("psnr").get<double>(), 10.0);
  EXPECT_LT(jd.at("ssim").get<double>(), 1.0);
  EXPECT_EQ(run_cli("eval image " + a + " /nonexistent/b.png").exit_code, 2);
}

}  // namespace
}  // namespace splatmap
