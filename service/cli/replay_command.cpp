// `splatmap replay`: reads any source end to end (the main job until the SLAM pipeline lands) and
// writes what it saw: the ground-truth trajectory (TUM format), a Gaussian map seeded from the
// depth of every n-th frame at its ground-truth pose (3DGS PLY, loads in splat viewers), and
// summary.json (frames, skips by reason, source throughput, map size). It then re-reads both
// files and checks them against what was written (file round trip through the evaluation code).

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/eval/ate.hpp"
#include "core/mapping/depth_seeding.hpp"
#include "drivers/source_factory.hpp"
#include "service/bus/lcmlog_source.hpp"
#include "service/cli/commands.hpp"
#include "service/cli/source_options.hpp"
#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"

namespace splatmap::cli {
namespace {

// Set by SIGINT/SIGTERM: the replay stops reading and still writes everything it has.
std::atomic<bool> g_stop_requested{false};
extern "C" void request_stop(int) { g_stop_requested = true; }

struct ReplayOptions {
  SourceConfig source;
  DepthSeedingConfig seeding;
  std::filesystem::path out_dir = "out";
  int64_t max_frames = -1;   // -1 = all
  int seed_every = 30;       // seed the map from every n-th delivered frame with a GT pose
  int progress_every = 100;  // progress line every n frames
};

nlohmann::json stats_json(const SourceStats& s) {
  nlohmann::json by_code = nlohmann::json::object();
  for (size_t c = 0; c < s.skipped_by_code.size(); ++c) {
    if (s.skipped_by_code[c] > 0)
      by_code[error_code_name(static_cast<ErrorCode>(c))] = s.skipped_by_code[c];
  }
  return {{"frames_delivered", s.frames_delivered},
          {"frames_skipped", s.frames_skipped},
          {"skipped_by_reason", by_code}};
}

// Re-reads the written files and compares them with the in-memory results; returns an error text.
std::string verify_outputs(const ReplayOptions& o, const Trajectory& gt, const GaussianMap& map,
                           nlohmann::json& summary) {
  auto traj = read_tum_trajectory_file(o.out_dir / "groundtruth.txt");
  if (!traj) return traj.error().to_string();
  if (gt.size() >= 3) {
    // No alignment: the file must give back the very poses that were written.
    auto ate = compute_ate(gt, *traj, AteConfig{.max_diff_s = 1e-6, .align = false});
    if (!ate) return ate.error().to_string();
    summary["trajectory_file_roundtrip_ate_rmse_m"] = ate->error_m.rmse;
  }
  auto back = read_ply_file(o.out_dir / "map.ply");
  if (!back) return back.error().to_string();
  if (back->size() != map.size()) return "map.ply holds a different number of Gaussians";
  return "";
}

int run_replay(const ReplayOptions& o) {
  auto source = bus::open_any_source(o.source);
  if (!source) {
    spdlog::error("cannot open source: {}", source.error().to_string());
    return 2;
  }
  if (auto err = o.seeding.validate()) {
    spdlog::error("{}", err->detail);
    return 2;
  }
  FrameSource& src = **source;
  spdlog::info("replaying {} ({}x{}) to {}", src.info().name, src.info().camera.width,
               src.info().camera.height, o.out_dir.string());
  RgbdFrame frame;
  Trajectory gt;
  GaussianMap map;
  const auto start = std::chrono::steady_clock::now();
  int64_t n = 0;
  g_stop_requested = false;
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  for (; o.max_frames < 0 || n < o.max_frames; ++n) {
    if (g_stop_requested) {
      spdlog::warn("stop requested after {} frames; writing outputs", n);
      break;
    }
    const ReadResult r = src.next(frame);
    if (r.status == ReadStatus::kEnd) break;
    if (r.status == ReadStatus::kSkipped) {
      spdlog::warn("frame {} skipped: {}", n, r.error->to_string());
      continue;
    }
    if (frame.T_w_c_gt) {
      if (gt.size() % o.seed_every == 0) {
        seed_gaussians_from_depth(frame, *frame.T_w_c_gt, o.seeding, frame.index, map);
      }
      gt.push_back({frame.t_s, *frame.T_w_c_gt});
    }
    if (o.progress_every > 0 && (n + 1) % o.progress_every == 0) {
      spdlog::info("{} frames, map {} Gaussians", n + 1, map.size());
    }
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const SourceStats& stats = src.stats();
  nlohmann::json summary = {
      {"source", src.info().name},
      {"width", src.info().camera.width},
      {"height", src.info().camera.height},
      {"frames", stats_json(stats)},
      {"elapsed_s", elapsed_s},
      {"frames_per_s", elapsed_s > 0 ? stats.frames_delivered / elapsed_s : 0.0},
      {"ground_truth_poses", gt.size()},
      {"map_gaussians", map.size()},
      {"stopped_early", g_stop_requested.load()},
  };
  if (auto err = write_tum_trajectory_file(o.out_dir / "groundtruth.txt", gt)) {
    spdlog::error("{}", err->to_string());
    return 1;
  }
  if (auto err = write_ply_file(o.out_dir / "map.ply", map)) {
    spdlog::error("{}", err->to_string());
    return 1;
  }
  if (const std::string bad = verify_outputs(o, gt, map, summary); !bad.empty()) {
    spdlog::error("output check failed: {}", bad);
    return 1;
  }
  if (auto err = write_file_atomic(o.out_dir / "summary.json", summary.dump(2) + "\n")) {
    spdlog::error("{}", err->to_string());
    return 1;
  }
  spdlog::info("{} frames delivered, {} skipped in {:.2f} s ({:.1f} frames/s); map {} Gaussians",
               stats.frames_delivered, stats.frames_skipped, elapsed_s,
               summary["frames_per_s"].get<double>(), map.size());
  spdlog::info("wrote {}/{{groundtruth.txt, map.ply, summary.json}}", o.out_dir.string());
  return 0;
}

}  // namespace

void register_replay_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ReplayOptions>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Read a source end to end; write its ground truth, a depth-seeded map, a summary");
  add_source_options(*cmd, opts->source);
  cmd->add_option("--out", opts->out_dir, "Output folder")->capture_default_str();
  cmd->add_option("--max-frames", opts->max_frames, "Stop after this many frames (-1: all)")
      ->capture_default_str();
  cmd->add_option("--seed-every", opts->seed_every, "Seed the map from every n-th posed frame")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--pixel-stride", opts->seeding.pixel_stride, "Map seeding pixel stride")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([opts, &exit_code] { exit_code = run_replay(*opts); });
}

}  // namespace splatmap::cli
