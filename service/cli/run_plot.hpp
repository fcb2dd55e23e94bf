#pragma once
// report.png of a `splatmap run` (OpenCV drawing only): the trajectory against ground truth from
// above (ATE-aligned, projected on the ground truth's two principal axes), the translation error
// over time with the tracking state of every frame as a band below it, and up to three sampled
// frames, each as its input (semantic prior M'_sem tinted red) beside the final map rendered at
// the estimated pose.

#include <filesystem>
#include <vector>

#include "core/common/status.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/raster/rasterizer.hpp"
#include "core/tracking/tracker.hpp"
#include "core/trajectory/trajectory.hpp"
#include "service/cli/run_report.hpp"

namespace splatmap::cli {

/// A frame's time and tracking state, for the state band.
struct StateMark {
  double t_s = 0.0;
  TrackingState state = TrackingState::kTracking;
};

/// Writes the report to `path` (PNG); its renders run on `ex`.
Status write_run_report_png(const std::filesystem::path& path, const Trajectory& ground_truth,
                            const Trajectory& estimate, const std::vector<StateMark>& states,
                            const std::vector<EvalSample>& samples, const GaussianMap& map,
                            const raster::RasterConfig& raster, Executor& ex);

}  // namespace splatmap::cli
