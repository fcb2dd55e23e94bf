#pragma once
// What `splatmap run` collects while the pipeline runs (RunLog: one fold per tracked frame on the
// tracking side, one per mapped keyframe on the mapping side) and the summary.json made from it.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/map/gaussian_map.hpp"
#include "core/pipeline/slam_pipeline.hpp"
#include "service/cli/run_plot.hpp"
#include "service/cli/run_report.hpp"
#include "service/config/pipeline_config_file.hpp"
#include "service/runtime/slam_runner.hpp"

namespace splatmap::cli {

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
  int final_refine_iterations = 0;    // after the source ended (SlamPipeline::final_refine)
  double final_refine_s = 0.0;
};

/// Folds one frame's result into the log (tracking side): trajectory, ground truth, timings,
/// frames.csv, masking, and a render-quality sample when the frame is every eval_every-th (from
/// eval_every / 2) or a keyframe (eval_every 0: none); with oracle_poses its tracking error.
void log_frame(const FrameResult& r, const ProcessedFrame& f, int eval_every, bool oracle_poses,
               RunLog& log);

/// Folds one keyframe's mapping result into the log (mapping thread, under the caller's lock).
void log_mapping(const MappingResult& m, RunLog& log);

/// Keyframes take the poses mapping left them at (refined with mapping.lr_pose_*): in the
/// trajectory and in the render-quality samples. Other frames keep tracking's pose.
void apply_keyframe_poses(const SlamPipeline& pipeline, RunLog& log);

/// summary.json: counters, ATE, render quality (`quality`: render_quality_json), timings, map
/// size and memory, compaction, masking, --oracle-poses errors.
nlohmann::json make_summary(const PipelineConfig& config, bool sync_mapping,
                            const std::string& source_name, const RunnerStats& stats,
                            const RunLog& log, const GaussianMap& map, const ProcessedFrame& last,
                            const nlohmann::json& quality);

}  // namespace splatmap::cli
