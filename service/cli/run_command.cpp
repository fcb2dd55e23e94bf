// `splatmap run`: the SLAM pipeline over any source, offline or paced. Writes DIR/trajectory.txt
// (TUM format, estimated camera-to-world poses), DIR/map.ply (3DGS PLY), DIR/groundtruth.txt
// (when the source has it), DIR/frames.csv (one line per frame: state, tracking quality, map
// size, time), DIR/report.png (run_plot.hpp) and DIR/summary.json (ATE, render quality of the
// final map at the estimated poses of every n-th frame with and without keyframes, frames/s,
// per-stage times, map size, peak RSS, masking). SIGINT/SIGTERM stop the run and still write
// everything.

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/pipeline/slam_pipeline.hpp"
#include "drivers/source_factory.hpp"
#include "service/bus/lcmlog_source.hpp"
#include "service/cli/commands.hpp"
#include "service/cli/run_log.hpp"
#include "service/cli/run_plot.hpp"
#include "service/cli/run_report.hpp"
#include "service/cli/source_options.hpp"
#include "service/config/pipeline_config_file.hpp"
#include "service/io/file_io.hpp"
#include "service/io/map_file.hpp"
#include "service/runtime/slam_runner.hpp"
#include "service/runtime/thread_pool.hpp"

namespace splatmap::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void request_run_stop(int) { g_stop = true; }

struct RunOptions {
  SourceConfig source;
  std::filesystem::path config_file;
  std::filesystem::path out_dir = "out/run";
  int64_t max_frames = -1;
  bool sync_mapping = false;
  bool oracle_poses = false;  // map at the ground truth (SlamPipeline::set_oracle_poses)
  int eval_every = 5;         // render-quality sample every n-th frame from n/2, plus every
                              // keyframe (0 = off)
  int final_refine = -1;      // mapping iterations once the source has ended (-1: the config's)
  double progress_s = 5.0;    // progress line period, seconds (0 = off)
};

Result<PipelineConfig> load_config(const RunOptions& o) {
  if (o.config_file.empty()) return PipelineConfig{};
  return load_pipeline_config_file(o.config_file);
}

/// The per-frame callback: trajectory, samples, timings, a progress line now and then.
SlamRunner::ResultCallback make_result_callback(const RunOptions& o, RunLog& log,
                                                const std::optional<int64_t>& total) {
  auto last_progress =
      std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
  auto start = *last_progress;
  return [&o, &log, total, last_progress, start](const FrameResult& r, const ProcessedFrame& f) {
    log_frame(r, f, o.eval_every, o.oracle_poses, log);
    const auto now = std::chrono::steady_clock::now();
    if (o.progress_s > 0 && now - *last_progress > std::chrono::duration<double>(o.progress_s)) {
      *last_progress = now;
      const double s = std::chrono::duration<double>(now - start).count();
      spdlog::info("frame {}{}  {:.1f} frames/s  map {} Gaussians  {} keyframes  {}", r.index + 1,
                   total ? "/" + std::to_string(*total) : "", log.track_ms.size() / s, r.map_size,
                   log.keyframes, tracking_state_name(r.state));
    }
  };
}

Status write_outputs(const RunOptions& o, const RunLog& log, const GaussianMap& map,
                     const raster::RasterConfig& raster, Executor& ex,
                     const nlohmann::json& summary) {
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (auto e = write_tum_trajectory_file(o.out_dir / "trajectory.txt", log.estimate)) return e;
  if (!log.ground_truth.empty()) {
    if (auto e = write_tum_trajectory_file(o.out_dir / "groundtruth.txt", log.ground_truth)) {
      return e;
    }
  }
  if (auto e = write_ply_file(o.out_dir / "map.ply", map)) return e;
  if (auto e = write_file_atomic(o.out_dir / "frames.csv", log.frames_csv)) return e;
  if (auto e = write_run_report_png(o.out_dir / "report.png", log.ground_truth, log.estimate,
                                    log.states, log.samples, map, raster, ex)) {
    return e;
  }
  return write_file_atomic(o.out_dir / "summary.json", summary.dump(2) + "\n");
}

int run_slam(const RunOptions& o) {
  Result<PipelineConfig> config = load_config(o);
  if (!config) {
    spdlog::error("bad config: {}", config.error().detail);
    return 2;
  }
  Result<std::unique_ptr<SemanticPrior>> prior = make_semantic_prior(config->masking);
  if (!prior) {
    spdlog::error("bad config: {}", prior.error().detail);
    return 2;
  }
  auto source = bus::open_any_source(o.source);
  if (!source) {
    spdlog::error("cannot open source: {}", source.error().to_string());
    return 2;
  }
  FrameSource& src = **source;
  spdlog::info("run: {} ({}x{}) processed at width {}, mapping {}, output {}", src.info().name,
               src.info().camera.width, src.info().camera.height, config->processing.width,
               o.sync_mapping ? "in turn" : "on its own thread", o.out_dir.string());
  if (o.oracle_poses && !src.info().has_ground_truth) {
    spdlog::error("--oracle-poses: source {} has no ground truth", src.info().name);
    return 2;
  }
  PipelinePools pools(*config);
  SlamPipeline pipeline(*config, pools.executors(), std::move(prior.value()));
  pipeline.set_oracle_poses(o.oracle_poses);
  RunnerConfig runner_config;
  runner_config.async_mapping = !o.sync_mapping;
  runner_config.drop_frames = o.source.pacing.real_time;
  runner_config.max_frames = o.max_frames;
  RunLog log;
  std::optional<int64_t> total = src.info().num_frames;
  if (o.max_frames >= 0 && (!total || *total > o.max_frames)) total = o.max_frames;
  std::mutex map_log_mutex;
  auto on_mapped = [&](const MappingResult& m) {
    const std::lock_guard<std::mutex> lock(map_log_mutex);
    log_mapping(m, log);
  };
  auto on_skip = [](int64_t n, const Error& e) {
    spdlog::warn("frame {} skipped: {}", n, e.to_string());
  };
  g_stop = false;
  std::signal(SIGINT, request_run_stop);
  std::signal(SIGTERM, request_run_stop);
  SlamRunner runner(pipeline, src, runner_config);
  const RunnerStats stats =
      runner.run(g_stop, make_result_callback(o, log, total), on_mapped, on_skip);
  if (stats.stopped) spdlog::warn("stop requested: writing what was processed");
  ThreadPool both_sides(config->tracking_threads + config->mapping_threads);  // both idle now
  if (!stats.stopped) {  // a stop request ends the run now, unrefined
    const FinalRefineResult r =
        final_refine_on(both_sides, pools, pipeline, g_stop, o.final_refine);
    log.final_refine_iterations = r.iterations;
    log.final_refine_s = r.seconds;
    if (log.final_refine_iterations > 0) {
      spdlog::info("final refinement: {} iterations over {} keyframes in {:.1f} s",
                   log.final_refine_iterations, pipeline.kept_keyframes(), log.final_refine_s);
    }
  }

  apply_keyframe_poses(pipeline, log);
  const std::shared_ptr<const GaussianMap> map = pipeline.map_snapshot();
  const GaussianMap empty_map;
  const GaussianMap& final_map = map ? *map : empty_map;
  const nlohmann::json quality =
      render_quality_json(final_map, log.samples, config->raster, both_sides);
  nlohmann::json summary = make_summary(*config, o.sync_mapping, src.info().name, stats, log,
                                        final_map, pipeline.last_frame(), quality);
  if (o.source.spec == "synthetic" && o.source.synthetic.moving_object) {
    summary["masking"]["ghost"] =
        ghost_residue_json(final_map, log.samples, o.source.synthetic, config->processing.width,
                           config->raster, both_sides);
  }
  const double fps = summary["fps"].get<double>();
  if (auto e = write_outputs(o, log, final_map, config->raster, both_sides, summary)) {
    spdlog::error("{}", e->to_string());
    return 1;
  }
  const auto& ate = summary["ate"];
  spdlog::info(
      "{} frames in {:.1f} s ({:.1f} frames/s), {} keyframes, {} lost; map {} Gaussians (peak "
      "{}, {} compactions); ATE RMSE {}; PSNR {} dB",
      stats.frames_tracked, stats.wall_s, fps, stats.keyframes, stats.lost_frames, final_map.size(),
      log.peak_gaussians, log.compaction_ms.size(),
      ate.is_null() ? "n/a" : fmt::format("{:.2f} cm", ate["rmse_m"].get<double>() * 100),
      quality["psnr_db"]["all"].is_null()
          ? "n/a"
          : fmt::format("{:.2f}", quality["psnr_db"]["all"].get<double>()));
  if (const auto& oracle = summary["oracle_poses"]; !oracle.is_null()) {
    const auto& m = oracle["mean_error_mm"];
    const auto& q = oracle["rms_error_mm"];
    spdlog::info(
        "oracle poses (mapped at the ground truth): tracking error per frame, camera x/y/z, mean "
        "{:.3f} / {:.3f} / {:.3f} mm, RMS {:.3f} / {:.3f} / {:.3f} mm, rotation {:.4f} deg",
        m[0].get<double>(), m[1].get<double>(), m[2].get<double>(), q[0].get<double>(),
        q[1].get<double>(), q[2].get<double>(), oracle["mean_rotation_error_deg"].get<double>());
  }
  const auto& ghost = summary["masking"]["ghost"];
  if (!ghost.is_null() && !ghost["ghost_residue"].is_null()) {
    spdlog::info("moving person: ghost residue {:.2f} % of its pixels (elsewhere {:.2f} % differ)",
                 100.0 * ghost["ghost_residue"].get<double>(),
                 100.0 * ghost["background_differs"].get<double>());
  }
  spdlog::info("wrote {}/{{trajectory.txt, map.ply, summary.json, report.png}}",
               o.out_dir.string());
  return 0;
}

}  // namespace

void register_run_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run the SLAM pipeline on a source; write trajectory, map and summary");
  add_source_options(*cmd, opts->source);
  cmd->add_option("--config", opts->config_file, "Pipeline YAML config (deploy/config/slam.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", opts->out_dir, "Output folder")->capture_default_str();
  cmd->add_option("--max-frames", opts->max_frames, "Stop after this many frames (-1: all)")
      ->capture_default_str();
  cmd->add_flag("--sync-mapping", opts->sync_mapping,
                "Map each keyframe before tracking the next frame (deterministic)");
  cmd->add_flag("--oracle-poses", opts->oracle_poses,
                "Diagnostic: map at the source's ground-truth poses; the trajectory keeps each "
                "frame's tracked pose, so ATE is tracking error against a correct map");
  cmd->add_option("--eval-every", opts->eval_every,
                  "Render quality on every n-th frame (from n/2) and every keyframe (0: off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option(
         "--final-refine", opts->final_refine,
         "Mapping iterations once the source has ended (one view each, from every keyframe held), "
         "instead of mapping.final_refine_per_keyframe per keyframe held; 0: none")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--progress-s", opts->progress_s, "Progress line period, s (0: off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([opts, &exit_code] { exit_code = run_slam(*opts); });
}

}  // namespace splatmap::cli
