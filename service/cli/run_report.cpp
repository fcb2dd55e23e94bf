#include "service/cli/run_report.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <numeric>
#include <string>

#include "core/eval/ate.hpp"
#include "core/eval/image_metrics.hpp"
#include "core/frame/processed_frame.hpp"
#include "drivers/synthetic/synthetic_source.hpp"

namespace splatmap::cli {
namespace {

/// PSNR of identical images is infinite; it is capped so means stay finite.
constexpr double kMaxPsnrDb = 99.0;

nlohmann::json mean_or_null(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace

nlohmann::json ghost_residue_json(const GaussianMap& map, const std::vector<EvalSample>& samples,
                                  const SyntheticConfig& synthetic, int processing_width,
                                  const raster::RasterConfig& raster_config, Executor& ex) {
  constexpr float kDiffers = 0.1f;
  SyntheticConfig with = synthetic, without = synthetic;
  with.moving_object = true;
  without.moving_object = false;
  with.depth_noise = without.depth_noise = false;
  const SyntheticSource person(with), empty(without);
  raster::Rasterizer raster(raster_config, ex);
  ProcessingConfig processing;
  processing.width = processing_width;
  RgbdFrame frame;
  ProcessedFrame clean, masked;
  int64_t person_px = 0, ghost_px = 0, other_px = 0, other_differs = 0;
  int used = 0;
  for (const EvalSample& s : samples) {
    if (!s.strided || !s.T_w_c_gt) continue;
    person.render(*s.T_w_c_gt, s.t_s, frame);
    prepare_frame(frame, processing, masked);  // weight 0 on the person
    empty.render(*s.T_w_c_gt, s.t_s, frame);
    prepare_frame(frame, processing, clean);
    raster::RenderView view;
    view.camera = clean.camera;
    view.T_c_w = s.T_w_c.inverse();
    const raster::RenderOutput& out = raster.forward(map, view);
    for (int y = 0; y < clean.height(); ++y) {
      const float* ref = clean.rgb.ptr<float>(y);
      const float* m = masked.weight.ptr<float>(y);
      const float* c = out.color.data() + 3 * static_cast<size_t>(y) * clean.width();
      for (int x = 0; x < clean.width(); ++x) {
        const float d = (std::abs(c[3 * x] - ref[3 * x]) + std::abs(c[3 * x + 1] - ref[3 * x + 1]) +
                         std::abs(c[3 * x + 2] - ref[3 * x + 2])) /
                        3.0f;
        if (m[x] < 0.5f) {
          ++person_px;
          ghost_px += d > kDiffers;
        } else {
          ++other_px;
          other_differs += d > kDiffers;
        }
      }
    }
    ++used;
  }
  if (used == 0) return nullptr;
  auto frac = [](int64_t a, int64_t b) {
    return b > 0 ? nlohmann::json(static_cast<double>(a) / static_cast<double>(b)) : nullptr;
  };
  return {{"person_pixels", person_px},
          {"ghost_residue", frac(ghost_px, person_px)},
          {"background_differs", frac(other_differs, other_px)},
          {"samples", used}};
}

nlohmann::json render_quality_json(const GaussianMap& map, const std::vector<EvalSample>& samples,
                                   const raster::RasterConfig& raster_config, Executor& ex) {
  raster::Rasterizer raster(raster_config, ex);
  std::vector<double> psnr[3], ssim[3];      // all, keyframes, non-keyframes
  std::vector<double> psnr_d[3], ssim_d[3];  // the same on valid-depth pixels
  std::vector<double> psnr_b[3];             // PSNR with the undistortion border counted
  cv::Mat render8;
  for (const EvalSample& s : samples) {
    raster::RenderView view;
    view.camera = s.camera;
    view.T_c_w = s.T_w_c.inverse();
    const raster::RenderOutput& out = raster.forward(map, view);
    cv::Mat render(out.height, out.width, CV_32FC3, const_cast<float*>(out.color.data()));
    render.convertTo(render8, CV_8UC3, 255.0);
    const Result<double> p = compute_psnr(render8, s.rgb8, s.sensed);
    const Result<double> pb = compute_psnr(render8, s.rgb8);
    const Result<double> q = compute_ssim(render8, s.rgb8, s.sensed);
    const Result<double> pd = compute_psnr(render8, s.rgb8, s.depth_valid);
    const Result<double> qd = compute_ssim(render8, s.rgb8, s.depth_valid);
    if (!p || !pb || !q || !pd || !qd) continue;
    auto add = [&](int g) {
      psnr[g].push_back(std::min(*p, kMaxPsnrDb));
      psnr_b[g].push_back(std::min(*pb, kMaxPsnrDb));
      ssim[g].push_back(*q);
      psnr_d[g].push_back(std::min(*pd, kMaxPsnrDb));
      ssim_d[g].push_back(*qd);
    };
    if (s.strided) add(0);
    if (s.keyframe) add(1);
    if (s.strided && !s.keyframe) add(2);
  }
  auto groups = [](const std::vector<double>* v) {
    return nlohmann::json{{"all", mean_or_null(v[0])},
                          {"keyframes", mean_or_null(v[1])},
                          {"non_keyframes", mean_or_null(v[2])}};
  };
  return {{"psnr_db", groups(psnr)},
          {"ssim", groups(ssim)},
          {"psnr_db_valid_depth", groups(psnr_d)},
          {"ssim_valid_depth", groups(ssim_d)},
          {"psnr_db_with_border", groups(psnr_b)},
          {"samples",
           {{"all", psnr[0].size()},
            {"keyframes", psnr[1].size()},
            {"non_keyframes", psnr[2].size()}}}};
}

nlohmann::json ate_json(const Trajectory& ground_truth, const Trajectory& estimate) {
  if (ground_truth.size() < 3 || estimate.size() < 3) return nullptr;
  const Result<AteResult> ate = compute_ate(ground_truth, estimate, AteConfig{});
  if (!ate) return nullptr;
  const ErrorStats& e = ate->error_m;
  return {{"rmse_m", e.rmse}, {"mean_m", e.mean}, {"median_m", e.median},
          {"max_m", e.max},   {"std_m", e.std},   {"count", e.count}};
}

nlohmann::json timing_json(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[static_cast<size_t>(q * (v.size() - 1) + 0.5)]; };
  return {{"median", at(0.5)},
          {"mean", std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size())},
          {"p90", at(0.9)},
          {"max", v.back()}};
}

double peak_rss_mib() {
  // VmHWM is this process image's high-water mark; getrusage's ru_maxrss is not reset by exec
  // and can report the parent's peak (e.g. a Python benchmark driver).
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
}

void OracleErrors::add(const SE3& T_w_c_gt, const std::optional<SE3>& tracked) {
  if (!origin_) origin_ = T_w_c_gt;
  if (!tracked) return;
  const SE3 e = (origin_->inverse() * T_w_c_gt).inverse() * *tracked;
  sum_ += e.translation();
  sum_sq_ += e.translation().cwiseAbs2();
  rotation_sum_rad_ += e.angle();
  ++frames_;
}

nlohmann::json OracleErrors::json() const {
  if (frames_ == 0) return nullptr;
  const double n = static_cast<double>(frames_);
  const Eigen::Vector3d mean = 1e3 * sum_ / n;
  const Eigen::Vector3d rms = 1e3 * (sum_sq_ / n).cwiseSqrt();
  return {{"frames", frames_},
          {"mean_error_mm", {mean.x(), mean.y(), mean.z()}},
          {"rms_error_mm", {rms.x(), rms.y(), rms.z()}},
          {"mean_rotation_error_deg", rotation_sum_rad_ / n * 180.0 / std::numbers::pi}};
}

}  // namespace splatmap::cli
