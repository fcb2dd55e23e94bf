#pragma once
// Evaluation of a `splatmap run` after the fact (never inside the processing loop): render
// quality of the final map at the estimated poses of sampled frames, trajectory error against
// ground truth, and timing statistics, as JSON for summary.json.

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/raster/rasterizer.hpp"
#include "core/trajectory/trajectory.hpp"
#include "drivers/synthetic/synthetic_config.hpp"

namespace splatmap::cli {

/// A frame kept for the render-quality evaluation.
struct EvalSample {
  cv::Mat rgb8;          ///< [H, W] CV_8UC3 observed colour at the processing resolution
  cv::Mat depth_valid;   ///< [H, W] CV_8UC1 255 where the observed depth is valid
  cv::Mat sensed;        ///< [H, W] CV_8UC1 255 where the sensor saw the scene (not the
                         ///< undistortion border); empty = everywhere
  PinholeCamera camera;  ///< processing-resolution intrinsics
  SE3 T_w_c;             ///< estimated pose
  bool keyframe = false;
  int64_t keyframe_id = -1;  ///< its keyframe id (FrameResult::keyframe_id)
  bool strided = false;      ///< one of the every-n-th frames (the "all" group)
  double t_s = 0.0;
  std::optional<SE3> T_w_c_gt;  ///< ground-truth pose, when the source has one
  cv::Mat static_mask8;         ///< [H, W] CV_8UC1 the frame's prior M'_sem, 255 = static
};

/// PSNR / SSIM of the map rendered at each sample's pose against its colour (the whole image
/// the sensor saw: every pixel but the undistortion border, EvalSample::sensed):
/// {"psnr_db": {"all", "keyframes", "non_keyframes"}, "ssim": {...}, "samples": {...}}, means
/// over the groups: "all" = the strided samples (every n-th frame, keyframes among them
/// included), "non_keyframes" = the strided samples that are not keyframes (views the map was
/// not optimised on), "keyframes" = every keyframe. Null where a group is empty. The same again
/// over the pixels with valid observed depth only: "psnr_db_valid_depth", "ssim_valid_depth";
/// and PSNR over every pixel, the border included: "psnr_db_with_border".
/// Renders run on `ex`.
nlohmann::json render_quality_json(const GaussianMap& map, const std::vector<EvalSample>& samples,
                                   const raster::RasterConfig& raster, Executor& ex);

/// Ghost residue of a synthetic run with the moving person (issue 13): the final map rendered at
/// each strided sample's estimated pose against the person-free scene rendered at its
/// ground-truth pose, at the processing resolution. A pixel differs when its mean |colour
/// difference| over the channels exceeds 0.1. {"person_pixels", "ghost_residue" (fraction of the
/// person's ground-truth pixels that differ), "background_differs" (the same fraction over the
/// other pixels: the map's error floor), "samples"}; null without samples with ground truth.
nlohmann::json ghost_residue_json(const GaussianMap& map, const std::vector<EvalSample>& samples,
                                  const SyntheticConfig& synthetic, int processing_width,
                                  const raster::RasterConfig& raster, Executor& ex);

/// --oracle-poses (SlamPipeline::set_oracle_poses): each tracked pose against the ground truth
/// relative to the first frame's, in the camera frame.
class OracleErrors {
 public:
  /// A frame's ground truth (the first call's is the origin) and, where tracked, its pose.
  void add(const SE3& T_w_c_gt, const std::optional<SE3>& tracked);
  /// {"frames", "mean_error_mm" (the tracker's bias per camera axis), "rms_error_mm",
  /// "mean_rotation_error_deg"}; null when no tracked pose was added.
  nlohmann::json json() const;

 private:
  std::optional<SE3> origin_;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero(), sum_sq_ = Eigen::Vector3d::Zero();
  double rotation_sum_rad_ = 0.0;
  int64_t frames_ = 0;
};

/// ATE (SE(3)-aligned RMSE etc.) of `estimate` against `ground_truth`, or null.
nlohmann::json ate_json(const Trajectory& ground_truth, const Trajectory& estimate);

/// {"median", "mean", "p90", "max"} of the values (ms); null when empty.
nlohmann::json timing_json(std::vector<double> values_ms);

/// Peak resident set size of this process, MiB.
double peak_rss_mib();

}  // namespace splatmap::cli
