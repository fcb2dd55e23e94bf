// `splatmap replay` end to end: outputs exist, parse, and agree with the source.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/data_dir.hpp"
#include "tests/support/time_scale.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("splatmap_test_replay_" + name);
  fs::remove_all(dir);
  return dir;
}

nlohmann::json read_summary(const fs::path& dir) {
  auto text = read_file_text(dir / "summary.json");
  return text ? nlohmann::json::parse(*text) : nlohmann::json();
}

TEST(ReplayCli, SyntheticWritesTrajectoryMapAndSummary) {
  const fs::path out = fresh_dir("synthetic");
  const auto r = test::run_cli(
      "replay --source synthetic --frames 25 --moving-object --out '" + out.string() + "'", true);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto traj = read_tum_trajectory_file(out / "groundtruth.txt");
  ASSERT_TRUE(traj) << traj.error().to_string();
  EXPECT_EQ(traj->size(), 25u);
  auto map = read_ply_file(out / "map.ply");
  ASSERT_TRUE(map) << map.error().to_string();
  EXPECT_GT(map->size(), 1000u);
  const nlohmann::json s = read_summary(out);
  EXPECT_EQ(s.at("source"), "synthetic");
  EXPECT_EQ(s.at("frames").at("frames_delivered"), 25);
  EXPECT_EQ(s.at("frames").at("frames_skipped"), 0);
  EXPECT_EQ(s.at("map_gaussians"), map->size());
  EXPECT_GT(s.at("frames_per_s").get<double>(), 0.0);
  EXPECT_LT(s.at("trajectory_file_roundtrip_ate_rmse_m").get<double>(), 1e-6);
  fs::remove_all(out);
}

TEST(ReplayCli, TumFolderWithACorruptFrameCountsTheSkip) {
  SKIP_WITHOUT_DATA("o3d_icl_livingroom_synth5");
  // Copy the 5-frame fixture and truncate one colour JPEG.
  const fs::path src = test::data_path("o3d_icl_livingroom_synth5");
  const fs::path data = fresh_dir("tum_data");
  fs::copy(src, data, fs::copy_options::recursive);
  for (auto& e : fs::recursive_directory_iterator(data)) {
    fs::permissions(e.path(), fs::perms::owner_write, fs::perm_options::add);
  }
  fs::resize_file(data / "rgb" / "0.066667.jpg", 2000);
  const fs::path out = fresh_dir("tum_out");
  const auto r = test::run_cli(
      "replay --source 'tum:" + data.string() + "' --out '" + out.string() + "'", true);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("corrupt_image"), std::string::npos) << r.output;
  const nlohmann::json s = read_summary(out);
  EXPECT_EQ(s.at("frames").at("frames_delivered"), 4);
  EXPECT_EQ(s.at("frames").at("frames_skipped"), 1);
  EXPECT_EQ(s.at("frames").at("skipped_by_reason").at("corrupt_image"), 1);
  EXPECT_EQ(read_tum_trajectory_file(out / "groundtruth.txt")->size(), 4u);
  fs::remove_all(data);
  fs::remove_all(out);
}

TEST(ReplayCli, InterruptStopsTheReplayAndKeepsTheOutputs) {
  const fs::path out = fresh_dir("interrupt");
  // A replay far longer than the 2 s (x time_scale()) before SIGINT arrives.
  const double wait_s = 2.0 * test::time_scale();
  const auto r =
      test::run_cli("replay --source synthetic --frames 100000 --out '" + out.string() + "'", true,
                    "timeout --preserve-status -s INT " + std::to_string(wait_s));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = read_summary(out);
  EXPECT_TRUE(s.at("stopped_early").get<bool>());
  const int64_t frames = s.at("frames").at("frames_delivered");
  EXPECT_GT(frames, 0);
  EXPECT_LT(frames, 100000);
  EXPECT_EQ(read_tum_trajectory_file(out / "groundtruth.txt")->size(), static_cast<size_t>(frames));
  EXPECT_TRUE(read_ply_file(out / "map.ply"));
  fs::remove_all(out);
}

TEST(ReplayCli, BadSourceExitsWithCode2AndAMessage) {
  const auto r = test::run_cli("replay --source tum:/nonexistent --out /tmp/x", true);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent"), std::string::npos) << r.output;
  EXPECT_EQ(test::run_cli("replay --source synthetic --frames 0 --out /tmp/x").exit_code, 2);
  EXPECT_EQ(test::run_cli("replay --no-such-option").exit_code, 2);
}

}  // namespace
}  // namespace splatmap
