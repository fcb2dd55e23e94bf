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
#include <cmath>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>

#include "core/eval/image_metrics.hpp"
#include "core/pipeline/slam_pipeline.hpp"
#include "drivers/source_factory.hpp"
#include "service/bus/lcmlog_source.hpp"
#include "service/cli/commands.hpp"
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
  int final_refine = 0;       // extra mapping iterations over the window at the end
  double progress_s = 5.0;    // progress line period, seconds (0 = off)
};

/// Everything the callbacks collect while the pipeline runs.
struct RunLog {
  Trajectory estimate, ground_truth;
  std::vector<std::pair<size_t, int64_t>> keyframe_estimates;  // (index in estimate, keyframe id)
  std::vector<EvalSample> samples;
  std::vector<double> track_ms, prepare_ms, render_ms, coarse_ms, fine_ms, map_ms;
  std::vector<double> map_iterations;
  std::string frames_csv =
      "index,t_s,state,segment,keyframe,inlier_ratio,coverage,rms_geo_m,rms_photo,"
      "coarse_iterations,fine_iterations,map_size,track_ms\n";
  int64_t last_map_size = 0;
  int64_t keyframes = 0;
  // Mapping side (under map_log_mutex).
  int64_t peak_gaussians = 0, peak_bytes = 0, cap_gaussians = 0, throttled = 0;
  MapMemory peak_memory;
  std::vector<double> compaction_ms, compaction_loss_ratio;
  int64_t compaction_removed = 0, compaction_merged_groups = 0, compaction_merged_members = 0;
  // Masking (tracking side: prior_*; mapping side, under map_log_mutex: the rest).
  std::vector<double> prior_masked, prior_iou, keyframe_masked, keyframe_iou;
  int64_t prior_failures = 0, breaker_trips = 0, backtrack_views = 0;
  double peak_prior_masked = 0.0, peak_geometric_dynamic = 0.0;  // the largest of one frame
  double cumulative_gaussians = 0.0;  // sum over frames of the tracked map's size
  std::vector<StateMark> states;      // report.png
  OracleErrors oracle;                // --oracle-poses (tracking side)
};

double mean_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

/// summary.json's "masking" (dynamic_masks.hpp).
nlohmann::json masking_json(const PipelineConfig& config, const RunLog& log) {
  auto mean_or_null = [](const std::vector<double>& v) {
    return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(mean_of(v));
  };
  return {{"enabled", config.masking.enabled},
          {"semantic", config.masking.semantic},
          {"mean_masked_fraction", mean_of(log.keyframe_masked)},
          {"breaker_trips", log.breaker_trips},
          {"peak_geometric_dynamic_fraction", log.peak_geometric_dynamic},
          {"mask_iou", mean_or_null(log.keyframe_iou)},
          {"prior_iou", mean_or_null(log.prior_iou)},
          {"prior_masked_fraction", mean_of(log.prior_masked)},
          {"peak_prior_masked_fraction", log.peak_prior_masked},
          {"prior_failures", log.prior_failures},
          {"backtrack_views", log.backtrack_views}};
}

/// summary.json's "map" and "compaction" (memory cap, map_budget.hpp).
void add_budget_json(const PipelineConfig& config, const RunLog& log, const GaussianMap& map,
                     nlohmann::json& summary) {
  summary["map"] = {{"peak_gaussians", log.peak_gaussians},
                    {"final_gaussians", map.size()},
                    {"peak_bytes", log.peak_bytes},
                    {"cap_gaussians", log.cap_gaussians},
                    {"cap_bytes", config.map_budget.max_bytes},
                    {"throttled", log.throttled},
                    {"cumulative_gaussians", log.cumulative_gaussians},
                    {"peak_memory_bytes",
                     {{"map_copies", log.peak_memory.map_copies},
                      {"optimizer", log.peak_memory.optimizer},
                      {"rasterizers", log.peak_memory.rasterizers},
                      {"keyframes", log.peak_memory.keyframes}}}};
  summary["compaction"] = {{"method", compaction_method_name(config.compaction.method)},
                           {"runs", log.compaction_ms.size()},
                           {"ms", timing_json(log.compaction_ms)},
                           {"removed", log.compaction_removed},
                           {"merged_groups", log.compaction_merged_groups},
                           {"merged_members", log.compaction_merged_members},
                           {"loss_after_over_before", timing_json(log.compaction_loss_ratio)}};
}

/// Folds one keyframe's mapping result into the log (mapping thread, under the caller's lock).
void log_mapping(const MappingResult& m, RunLog& log) {
  log.map_ms.push_back(m.time_ms);
  log.map_iterations.push_back(m.iterations);
  log.peak_gaussians = std::max(log.peak_gaussians, m.peak_size);
  if (m.memory.total() > log.peak_bytes) {
    log.peak_bytes = m.memory.total();
    log.peak_memory = m.memory;
  }
  log.cap_gaussians = m.cap;
  log.throttled += m.throttled;
  log.keyframe_masked.push_back(m.masked_fraction);
  if (!std::isnan(m.mask_iou)) log.keyframe_iou.push_back(m.mask_iou);
  log.breaker_trips += m.breaker_tripped;
  log.peak_geometric_dynamic = std::max(log.peak_geometric_dynamic, m.geometric_dynamic_fraction);
  log.backtrack_views += m.backtrack_views;
  for (const CompactionRun& c : m.compactions) {
    log.compaction_ms.push_back(c.time_ms);
    if (c.loss_before > 0.0) log.compaction_loss_ratio.push_back(c.loss_after / c.loss_before);
    log.compaction_removed += c.report.removed;
    log.compaction_merged_groups += c.report.merged_groups;
    log.compaction_merged_members += c.report.merged_members;
    spdlog::debug("compaction: {} -> {} Gaussians in {:.0f} ms ({} merged into {}, {} removed)",
                  c.report.input, c.report.output, c.time_ms, c.report.merged_members,
                  c.report.merged_groups, c.report.removed);
  }
}

nlohmann::json stats_json(const RunnerStats& s) {
  return {{"frames_read", s.frames_read},
          {"frames_skipped", s.frames_skipped},
          {"frames_dropped", s.frames_dropped},
          {"frames_tracked", s.frames_tracked},
          {"keyframes", s.keyframes},
          {"keyframes_dropped", s.keyframes_dropped},
          {"keyframes_mapped", s.keyframes_mapped},
          {"idle_iterations", s.idle_iterations},
          {"lost_frames", s.lost_frames},
          {"recoveries", s.recoveries},
          {"new_segments", s.new_segments},
          {"stopped_early", s.stopped}};
}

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
    if (r.state != TrackingState::kLost) {
      if (r.keyframe_id >= 0) {
        log.keyframe_estimates.emplace_back(log.estimate.size(), r.keyframe_id);
      }
      log.estimate.push_back({r.t_s, r.T_w_c});
    }
    if (f.T_w_c_gt) log.ground_truth.push_back({r.t_s, *f.T_w_c_gt});
    if (o.oracle_poses && f.T_w_c_gt) {
      const bool tracked =
          r.state != TrackingState::kLost && r.state != TrackingState::kInitializing;
      log.oracle.add(*f.T_w_c_gt, tracked ? std::optional<SE3>(r.T_w_c) : std::nullopt);
    }
    log.track_ms.push_back(r.timings.track_ms);
    log.prepare_ms.push_back(r.timings.prepare_ms);
    log.render_ms.push_back(r.timings.render_ms);
    log.coarse_ms.push_back(r.timings.coarse_ms);
    log.fine_ms.push_back(r.timings.fine_ms);
    log.last_map_size = r.map_size;
    log.cumulative_gaussians += static_cast<double>(r.map_size);
    log.states.push_back({r.t_s, r.state});
    log.prior_masked.push_back(r.masked_fraction);
    log.peak_prior_masked = std::max(log.peak_prior_masked, r.masked_fraction);
    if (!std::isnan(r.prior_iou)) log.prior_iou.push_back(r.prior_iou);
    log.prior_failures += r.prior_failed;
    log.frames_csv += fmt::format(
        "{},{:.6f},{},{},{},{:.4f},{:.4f},{:.5f},{:.4f},{},{},{},{:.2f}\n", r.index, r.t_s,
        tracking_state_name(r.state), r.segment, r.is_keyframe ? 1 : 0, r.quality.inlier_ratio,
        r.quality.coverage, r.quality.rms_geo_m, r.quality.rms_photo, r.quality.coarse_iterations,
        r.quality.fine_iterations, r.map_size, r.timings.track_ms);
    if (r.is_keyframe) ++log.keyframes;
    if (r.state == TrackingState::kLost) spdlog::debug("frame {} lost", r.index);
    if (r.state == TrackingState::kRecovered) spdlog::info("frame {}: tracking recovered", r.index);
    if (r.state == TrackingState::kNewSegment) {
      spdlog::warn("frame {}: lost for over tracking.reinit_after_s, map segment {} starts here",
                   r.index, r.segment);
    }
    // Strided samples sit between the keyframes of a max_interval = eval_every cadence.
    const bool strided = o.eval_every > 0 && r.index % o.eval_every == o.eval_every / 2;
    if (o.eval_every > 0 && (strided || r.is_keyframe) && r.state != TrackingState::kLost) {
      EvalSample s;
      s.depth_valid = valid_depth_mask(f.depth_m);
      if (!f.no_data.empty()) cv::compare(f.no_data, 0, s.sensed, cv::CMP_EQ);
      s.camera = f.camera;
      s.T_w_c = r.T_w_c;
      s.keyframe = r.is_keyframe;
      s.keyframe_id = r.keyframe_id;
      s.strided = strided;
      s.t_s = r.t_s;
      s.T_w_c_gt = f.T_w_c_gt;
      f.rgb.convertTo(s.rgb8, CV_8UC3, 255.0);
      f.weight.convertTo(s.static_mask8, CV_8UC1, 255.0);
      log.samples.push_back(std::move(s));
    }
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

/// summary.json: counters, ATE, render quality, timings, memory.
nlohmann::json make_summary(const RunOptions& o, const std::string& source_name,
                            const RunnerStats& stats, const RunLog& log, const GaussianMap& map,
                            const ProcessedFrame& last, double refine_s,
                            const nlohmann::json& quality) {
  const double fps = stats.wall_s > 0 ? stats.frames_tracked / stats.wall_s : 0.0;
  nlohmann::json summary = {
      {"source", source_name},
      {"frames", stats.frames_tracked},
      {"keyframes", stats.keyframes},
      {"lost_frames", stats.lost_frames},
      {"wall_s", stats.wall_s},
      {"fps", fps},
      {"final_refine_s", refine_s},
      {"runner", stats_json(stats)},
      {"ate", ate_json(log.ground_truth, log.estimate)},
      {"map_size", map.size()},
      {"peak_rss_mb", peak_rss_mib()},
      {"processing",
       {{"width", last.width()}, {"height", last.height()}, {"sync_mapping", o.sync_mapping}}},
      {"timings_ms",
       {{"track", timing_json(log.track_ms)},
        {"prepare", timing_json(log.prepare_ms)},
        {"render", timing_json(log.render_ms)},
        {"coarse", timing_json(log.coarse_ms)},
        {"fine", timing_json(log.fine_ms)},
        {"map_per_keyframe", timing_json(log.map_ms)}}},
      {"mapping_iterations_per_keyframe", timing_json(log.map_iterations)},
  };
  for (const char* key : {"track", "map_per_keyframe"}) {  // flat keys for the bench table
    const nlohmann::json t = summary["timings_ms"][key];
    summary["timings_ms"][std::string(key) + "_median"] =
        t.is_null() ? nlohmann::json(0.0) : t["median"];
  }
  summary["psnr_db"] = quality["psnr_db"];
  summary["ssim"] = quality["ssim"];
  summary["psnr_db_valid_depth"] = quality["psnr_db_valid_depth"];
  summary["ssim_valid_depth"] = quality["ssim_valid_depth"];
  summary["psnr_db_with_border"] = quality["psnr_db_with_border"];
  summary["eval_samples"] = quality["samples"];
  return summary;
}

/// Keyframes take the poses mapping left them at (refined with mapping.lr_pose_*): in the
/// trajectory and in the render-quality samples. Other frames keep tracking's pose.
void apply_keyframe_poses(const SlamPipeline& pipeline, RunLog& log) {
  for (const auto& [index, id] : log.keyframe_estimates) {
    if (const std::optional<SE3> T = pipeline.keyframe_pose(id)) log.estimate[index].T_w_c = *T;
  }
  for (EvalSample& s : log.samples) {
    if (s.keyframe_id < 0) continue;
    if (const std::optional<SE3> T = pipeline.keyframe_pose(s.keyframe_id)) s.T_w_c = *T;
  }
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
  const auto t_refine = std::chrono::steady_clock::now();
  if (o.final_refine > 0) pipeline.refine(o.final_refine, 0.0);
  const double refine_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_refine).count();

  apply_keyframe_poses(pipeline, log);
  const std::shared_ptr<const GaussianMap> map = pipeline.map_snapshot();
  const GaussianMap empty_map;
  const GaussianMap& final_map = map ? *map : empty_map;
  ThreadPool eval_pool(config->tracking_threads + config->mapping_threads);  // both sides idle now
  const nlohmann::json quality =
      render_quality_json(final_map, log.samples, config->raster, eval_pool);
  nlohmann::json summary = make_summary(o, src.info().name, stats, log, final_map,
                                        pipeline.last_frame(), refine_s, quality);
  add_budget_json(*config, log, final_map, summary);
  summary["masking"] = masking_json(*config, log);
  summary["oracle_poses"] = log.oracle.json();
  if (o.source.spec == "synthetic" && o.source.synthetic.moving_object) {
    summary["masking"]["ghost"] =
        ghost_residue_json(final_map, log.samples, o.source.synthetic, config->processing.width,
                           config->raster, eval_pool);
  }
  const double fps = summary["fps"].get<double>();
  if (auto e = write_outputs(o, log, final_map, config->raster, eval_pool, summary)) {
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
  cmd->add_option("--final-refine", opts->final_refine,
                  "Extra mapping iterations over the keyframe window at the end")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--progress-s", opts->progress_s, "Progress line period, s (0: off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([opts, &exit_code] { exit_code = run_slam(*opts); });
}

}  // namespace splatmap::cli
