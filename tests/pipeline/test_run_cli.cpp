// `splatmap run` end to end on the synthetic scene: outputs exist, parse and agree.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"
#include "tests/support/cli_runner.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("splatmap_test_run_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(RunCli, SyntheticWritesTrajectoryMapAndSummary) {
  const fs::path out = fresh_dir("synthetic");
  ASSERT_FALSE(write_file_atomic(out / "fast.yaml",
                                 "processing:\n  width: 160\nmapping:\n  max_iterations: 8\n"));
  const auto r = test::run_cli("run --source synthetic --frames 30 --sync-mapping --config '" +
                                   (out / "fast.yaml").string() + "' --out '" + out.string() + "'",
                               true);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto traj = read_tum_trajectory_file(out / "trajectory.txt");
  ASSERT_TRUE(traj) << traj.error().to_string();
  EXPECT_EQ(traj->size(), 30u);
  auto gt = read_tum_trajectory_file(out / "groundtruth.txt");
  ASSERT_TRUE(gt);
  EXPECT_EQ(gt->size(), 30u);
  auto map = read_ply_file(out / "map.ply");
  ASSERT_TRUE(map) << map.error().to_string();
  auto text = read_file_text(out / "summary.json");
  ASSERT_TRUE(text);
  const nlohmann::json s = nlohmann::json::parse(*text);
  EXPECT_EQ(s.at("frames"), 30);
  EXPECT_EQ(s.at("map_size"), map->size());
  EXPECT_EQ(s.at("processing").at("width"), 160);
  EXPECT_LT(s.at("ate").at("rmse_m").get<double>(), 0.02);
  EXPECT_GT(s.at("psnr_db").at("all").get<double>(), 20.0);
  EXPECT_EQ(s.at("eval_samples").at("all"), 6);  // frames 2, 7, ..., 27
  EXPECT_EQ(s.at("eval_samples").at("keyframes"), s.at("keyframes"));
  EXPECT_GT(s.at("fps").get<double>(), 0.0);
  EXPECT_GT(s.at("peak_rss_mb").get<double>(), 10.0);
  EXPECT_FALSE(s.at("timings_ms").at("track").is_null());
  EXPECT_EQ(s.at("map").at("final_gaussians"), map->size());
  EXPECT_EQ(s.at("map").at("cap_gaussians"), 150000);
  EXPECT_GT(s.at("map").at("peak_bytes").get<int64_t>(), 0);
  EXPECT_EQ(s.at("compaction").at("method"), "masc");
  EXPECT_EQ(s.at("compaction").at("runs"), 0);  // 30 frames stay far below the cap
  EXPECT_EQ(s.at("masking").at("enabled"), true);
  EXPECT_EQ(s.at("masking").at("semantic"), "recording");
  EXPECT_EQ(s.at("masking").at("prior_masked_fraction"), 0.0);  // no person, static room
  // M_map still leaves out what the tracking render saw thinly (new parts of the view).
  EXPECT_LT(s.at("masking").at("mean_masked_fraction").get<double>(), 0.1);
  EXPECT_EQ(s.at("masking").at("breaker_trips"), 0);
  EXPECT_TRUE(s.at("masking").at("mask_iou").is_null());  // no ground-truth masks
  EXPECT_FALSE(s.at("masking").contains("ghost"));
  EXPECT_GT(s.at("map").at("cumulative_gaussians").get<double>(), 0.0);
  {  // report.png: the trajectory, error, states and sampled frames
    const cv::Mat report = cv::imread((out / "report.png").string());
    ASSERT_FALSE(report.empty());
    EXPECT_EQ(report.cols, 1200);
    EXPECT_GT(cv::countNonZero(report.reshape(1) < 250), 10000);  // it is drawn on
  }

  // `splatmap compact` on the saved map: every method, a ratio, and bad arguments.
  for (const char* method : {"masc", "kmeans", "opacity", "random"}) {
    const fs::path compacted = out / (std::string(method) + ".ply");
    const auto c = test::run_cli("compact '" + (out / "map.ply").string() + "' '" +
                                     compacted.string() + "' --ratio 0.4 --method " + method,
                                 true);
    ASSERT_EQ(c.exit_code, 0) << c.output;
    auto small = read_ply_file(compacted);
    ASSERT_TRUE(small) << small.error().to_string();
    EXPECT_LE(small->size(), map->size() * 4 / 10) << method;
    EXPECT_GT(small->size(), map->size() * 3 / 10) << method;
    EXPECT_FALSE(small->validate().has_value()) << method;
  }
  const auto none = test::run_cli("compact '" + (out / "map.ply").string() + "' '" +
                                      (out / "zero.ply").string() + "' --ratio 0",
                                  true);
  ASSERT_EQ(none.exit_code, 0) << none.output;
  auto zero = read_ply_file(out / "zero.ply");
  ASSERT_TRUE(zero) << zero.error().to_string();
  EXPECT_EQ(zero->size(), 0u);
  const auto bad = test::run_cli("compact '" + (out / "map.ply").string() + "' '" +
                                     (out / "x.ply").string() + "' --method fancy",
                                 true);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--method"), std::string::npos) << bad.output;

  // `splatmap render` at every 10th estimated pose, then the render read back as a TUM source.
  const fs::path render = out / "render";
  const auto rr = test::run_cli("render --map '" + (out / "map.ply").string() + "' --trajectory '" +
                                    (out / "trajectory.txt").string() +
                                    "' --camera 525,525,319.5,239.5,640,480 --every 10 --out '" +
                                    render.string() + "'",
                                true);
  ASSERT_EQ(rr.exit_code, 0) << rr.output;
  size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(render / "rgb"))
    pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 3u);  // poses 0, 10, 20
  for (const char* f : {"rgb.txt", "depth.txt", "associations.txt", "camera.yaml"}) {
    EXPECT_TRUE(fs::exists(render / f)) << f;
  }
  const auto back =
      test::run_cli("run --source 'tum:" + render.string() +
                        "' --sync-mapping --progress-s 0 --out '" + (out / "rerun").string() + "'",
                    true);
  ASSERT_EQ(back.exit_code, 0) << back.output;
  auto rerun = read_file_text(out / "rerun" / "summary.json");
  ASSERT_TRUE(rerun);
  const nlohmann::json rs = nlohmann::json::parse(*rerun);
  EXPECT_EQ(rs.at("frames"), 3);
  EXPECT_EQ(rs.at("lost_frames"), 0);
  const auto no_camera = test::run_cli("render --map '" + (out / "map.ply").string() +
                                           "' --trajectory '" + (out / "trajectory.txt").string() +
                                           "' --camera 1,2,3 --out '" + render.string() + "'",
                                       true);
  EXPECT_EQ(no_camera.exit_code, 2);
  EXPECT_NE(no_camera.output.find("--camera"), std::string::npos) << no_camera.output;
  fs::remove_all(out);
}

TEST(RunCli, BadConfigValueIsRejectedNamingTheField) {
  const fs::path out = fresh_dir("badconfig");
  ASSERT_FALSE(write_file_atomic(out / "bad.yaml", "keyframes:\n  max_interval: 0\n"));
  const auto r = test::run_cli("run --source synthetic --frames 3 --config '" +
                                   (out / "bad.yaml").string() + "' --out '" + out.string() + "'",
                               true);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("keyframes.max_interval"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  // A semantic model that does not load stops the run at start-up, naming the field and file.
  ASSERT_FALSE(write_file_atomic(out / "junk.onnx", "not a model"));
  ASSERT_FALSE(write_file_atomic(
      out / "onnx.yaml", "masking:\n  semantic: \"onnx:" + (out / "junk.onnx").string() + "\"\n"));
  const auto m = test::run_cli("run --source synthetic --frames 3 --config '" +
                                   (out / "onnx.yaml").string() + "' --out '" + out.string() + "'",
                               true);
  EXPECT_EQ(m.exit_code, 2);
  EXPECT_NE(m.output.find("masking.semantic"), std::string::npos) << m.output;
  EXPECT_NE(m.output.find("junk.onnx"), std::string::npos) << m.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  // Bus masks are the daemon's: splatmap run says so instead of running unmasked.
  ASSERT_FALSE(write_file_atomic(out / "bus.yaml", "masking:\n  semantic: bus\n"));
  const auto b = test::run_cli("run --source synthetic --frames 3 --config '" +
                                   (out / "bus.yaml").string() + "' --out '" + out.string() + "'",
                               true);
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_NE(b.output.find("only splatmapd reads"), std::string::npos) << b.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace splatmap
