#include "service/cli/run_log.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/eval/image_metrics.hpp"
#include "service/io/file_io.hpp"

namespace splatmap::cli {
namespace {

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

/// The frame as a render-quality sample at its estimated pose.
EvalSample eval_sample(const FrameResult& r, const ProcessedFrame& f, bool strided) {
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
  return s;
}

}  // namespace

void log_frame(const FrameResult& r, const ProcessedFrame& f, int eval_every, bool oracle_poses,
               RunLog& log) {
  if (r.state != TrackingState::kLost) {
    if (r.keyframe_id >= 0) {
      log.keyframe_estimates.emplace_back(log.estimate.size(), r.keyframe_id);
    }
    log.estimate.push_back({r.t_s, r.T_w_c});
  }
  if (f.T_w_c_gt) log.ground_truth.push_back({r.t_s, *f.T_w_c_gt});
  if (oracle_poses && f.T_w_c_gt) {
    const bool tracked = r.state != TrackingState::kLost && r.state != TrackingState::kInitializing;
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
  const bool strided = eval_every > 0 && r.index % eval_every == eval_every / 2;
  if (eval_every > 0 && (strided || r.is_keyframe) && r.state != TrackingState::kLost) {
    log.samples.push_back(eval_sample(r, f, strided));
  }
}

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

void apply_keyframe_poses(const SlamPipeline& pipeline, RunLog& log) {
  for (const auto& [index, id] : log.keyframe_estimates) {
    if (const std::optional<SE3> T = pipeline.keyframe_pose(id)) log.estimate[index].T_w_c = *T;
  }
  for (EvalSample& s : log.samples) {
    if (s.keyframe_id < 0) continue;
    if (const std::optional<SE3> T = pipeline.keyframe_pose(s.keyframe_id)) s.T_w_c = *T;
  }
}

nlohmann::json make_summary(const PipelineConfig& config, bool sync_mapping,
                            const std::string& source_name, const RunnerStats& stats,
                            const RunLog& log, const GaussianMap& map, const ProcessedFrame& last,
                            const nlohmann::json& quality) {
  const double fps = stats.wall_s > 0 ? stats.frames_tracked / stats.wall_s : 0.0;
  nlohmann::json summary = {
      {"source", source_name},
      {"frames", stats.frames_tracked},
      {"keyframes", stats.keyframes},
      {"lost_frames", stats.lost_frames},
      {"wall_s", stats.wall_s},
      {"fps", fps},
      {"final_refine", {{"iterations", log.final_refine_iterations}, {"s", log.final_refine_s}}},
      {"runner", stats_json(stats)},
      {"ate", ate_json(log.ground_truth, log.estimate)},
      {"map_size", map.size()},
      {"peak_rss_mb", peak_rss_mib()},
      {"processing",
       {{"width", last.width()}, {"height", last.height()}, {"sync_mapping", sync_mapping}}},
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
  add_budget_json(config, log, map, summary);
  summary["masking"] = masking_json(config, log);
  summary["oracle_poses"] = log.oracle.json();
  return summary;
}

}  // namespace splatmap::cli
