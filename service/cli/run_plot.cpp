#include "service/cli/run_plot.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/eval/association.hpp"
#include "core/eval/ate.hpp"

namespace splatmap::cli {
namespace {

constexpr int kPanelW = 600;
constexpr int kPanelH = 420;
constexpr int kThumbW = 195;
constexpr int kSamplesH = 210;  // room for 4:3 thumbnails and their labels
constexpr int kMargin = 40;
const cv::Scalar kBlack(0, 0, 0), kGrey(160, 160, 160), kBlue(200, 90, 20), kRed(40, 40, 220);

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45,
          const cv::Scalar& color = kBlack) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

cv::Scalar state_color(TrackingState s) {
  switch (s) {
    case TrackingState::kTracking:
      return {80, 170, 60};
    case TrackingState::kLost:
      return kRed;
    case TrackingState::kRecovered:
      return {0, 160, 240};
    case TrackingState::kNewSegment:
      return {170, 60, 170};
    case TrackingState::kInitializing:
      break;
  }
  return kGrey;
}

/// Maps data coordinates into a panel rectangle (y up), keeping the aspect when `equal`.
struct Axes {
  cv::Rect box;
  double x0, x1, y0, y1;
  cv::Point at(double x, double y) const {
    return {box.x + static_cast<int>((x - x0) / (x1 - x0) * box.width),
            box.y + box.height - static_cast<int>((y - y0) / (y1 - y0) * box.height)};
  }
};

Axes make_axes(cv::Rect box, double x0, double x1, double y0, double y1, bool equal) {
  if (!(x1 > x0)) x1 = x0 + 1e-3;
  if (!(y1 > y0)) y1 = y0 + 1e-3;
  if (equal) {
    const double sx = (x1 - x0) / box.width, sy = (y1 - y0) / box.height, s = std::max(sx, sy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * box.width;
    x1 = cx + 0.5 * s * box.width;
    y0 = cy - 0.5 * s * box.height;
    y1 = cy + 0.5 * s * box.height;
  }
  return {box, x0, x1, y0, y1};
}

void draw_trajectories(cv::Mat& img, cv::Rect panel, const Trajectory& gt, const Trajectory& est) {
  text(img, "trajectory from above (black: ground truth, blue: estimate, aligned)",
       {panel.x + 10, panel.y + 20});
  const cv::Rect box(panel.x + kMargin, panel.y + kMargin, panel.width - 2 * kMargin,
                     panel.height - 2 * kMargin);
  cv::rectangle(img, box, kGrey);
  std::vector<Eigen::Vector3d> g, e;
  Sim3Transform align;
  if (gt.size() >= 3 && est.size() >= 3) {
    if (const Result<AteResult> ate = compute_ate(gt, est)) align = ate->T_ref_est;
  }
  for (const StampedPose& p : gt) g.push_back(p.T_w_c.translation());
  for (const StampedPose& p : est) e.push_back(align * p.T_w_c.translation());
  const std::vector<Eigen::Vector3d>& ref = g.empty() ? e : g;
  if (ref.empty()) return text(img, "no poses", {box.x + 10, box.y + 20});
  // Top view: the reference's two principal axes.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : ref) mean += p;
  mean /= static_cast<double>(ref.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : ref) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d a = eig.eigenvectors().col(2), b = eig.eigenvectors().col(1);
  auto uv = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d((p - mean).dot(a), (p - mean).dot(b));
  };
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto* v : {&g, &e}) {
    for (const auto& p : *v) {
      const Eigen::Vector2d q = uv(p);
      x0 = std::min(x0, q.x()), x1 = std::max(x1, q.x());
      y0 = std::min(y0, q.y()), y1 = std::max(y1, q.y());
    }
  }
  const double pad = 0.05 * std::max(x1 - x0, y1 - y0) + 1e-3;
  const Axes ax = make_axes(box, x0 - pad, x1 + pad, y0 - pad, y1 + pad, true);
  for (const auto& [v, color] : {std::pair{&g, kBlack}, std::pair{&e, kBlue}}) {
    for (size_t i = 1; i < v->size(); ++i) {
      const Eigen::Vector2d p = uv((*v)[i - 1]), q = uv((*v)[i]);
      cv::line(img, ax.at(p.x(), p.y()), ax.at(q.x(), q.y()), color, 1, cv::LINE_AA);
    }
  }
  const double span = ax.x1 - ax.x0;
  const double bar = std::pow(10.0, std::floor(std::log10(span / 3)));
  const cv::Point b0(box.x + 10, box.y + box.height - 10);
  cv::line(img, b0, {b0.x + static_cast<int>(bar / span * box.width), b0.y}, kBlack, 2);
  text(img, fmt::format("{:g} m", bar), {b0.x, b0.y - 6}, 0.4);
}

void draw_error(cv::Mat& img, cv::Rect panel, const Trajectory& gt, const Trajectory& est,
                const std::vector<StateMark>& states) {
  text(img, "translation error after alignment (cm) and tracking state",
       {panel.x + 10, panel.y + 20});
  const cv::Rect box(panel.x + kMargin, panel.y + kMargin, panel.width - 2 * kMargin,
                     panel.height - 2 * kMargin - 30);
  cv::rectangle(img, box, kGrey);
  const double t0 = states.empty() ? 0.0 : states.front().t_s;
  const double t1 = states.empty() ? 1.0 : std::max(states.back().t_s, t0 + 1e-3);
  std::vector<std::pair<double, double>> err;  // t, cm
  if (gt.size() >= 3 && est.size() >= 3) {
    if (const Result<AteResult> ate = compute_ate(gt, est)) {
      for (const AssociatedPair& p : associate_by_time(gt, est, AteConfig{}.max_diff_s)) {
        const Eigen::Vector3d d = gt[p.ref_index].T_w_c.translation() -
                                  ate->T_ref_est * est[p.est_index].T_w_c.translation();
        err.push_back({est[p.est_index].t_s, 100.0 * d.norm()});
      }
    }
  }
  std::sort(err.begin(), err.end());
  double emax = 1.0;
  for (const auto& [t, e] : err) emax = std::max(emax, e);
  const Axes ax = make_axes(box, t0, t1, 0.0, 1.1 * emax, false);
  for (size_t i = 1; i < err.size(); ++i) {
    cv::line(img, ax.at(err[i - 1].first, err[i - 1].second), ax.at(err[i].first, err[i].second),
             kBlue, 1, cv::LINE_AA);
  }
  if (err.empty()) text(img, "no ground truth", {box.x + 10, box.y + 20});
  text(img, fmt::format("{:.1f}", 1.1 * emax), {panel.x + 4, box.y + 12}, 0.4);
  text(img, "0", {panel.x + 20, box.y + box.height}, 0.4);
  const int band_y = box.y + box.height + 4;
  text(img, fmt::format("{:.1f} s", t0), {box.x, band_y + 30}, 0.4);
  text(img, fmt::format("{:.1f} s", t1), {box.x + box.width - 40, band_y + 30}, 0.4);
  for (size_t i = 0; i < states.size(); ++i) {
    const double ta = states[i].t_s, tb = i + 1 < states.size() ? states[i + 1].t_s : t1;
    const int xa = ax.at(ta, 0).x, xb = std::max(xa + 1, ax.at(tb, 0).x);
    cv::rectangle(img, cv::Rect(xa, band_y, xb - xa, 16), state_color(states[i].state), cv::FILLED);
  }
  int lx = box.x;
  for (TrackingState s : {TrackingState::kTracking, TrackingState::kLost, TrackingState::kRecovered,
                          TrackingState::kNewSegment}) {
    cv::rectangle(img, cv::Rect(lx + 60, band_y + 21, 10, 10), state_color(s), cv::FILLED);
    text(img, tracking_state_name(s), {lx + 74, band_y + 30}, 0.4);
    lx += 105;
  }
}

void draw_samples(cv::Mat& img, cv::Rect panel, const std::vector<EvalSample>& samples,
                  const GaussianMap& map, const raster::RasterConfig& raster_config, Executor& ex) {
  text(img, "input (prior mask in red) | final map at the estimated pose",
       {panel.x + 10, panel.y + 20});
  std::vector<const EvalSample*> picks;
  std::vector<const EvalSample*> strided;
  for (const EvalSample& s : samples) {
    if (s.strided) strided.push_back(&s);
  }
  for (int k = 0; k < 3 && !strided.empty(); ++k) {
    const EvalSample* s = strided[std::min(strided.size() - 1, k * (strided.size() - 1) / 2)];
    if (picks.empty() || picks.back() != s) picks.push_back(s);
  }
  raster::Rasterizer raster(raster_config, ex);
  int x = panel.x + 10;
  for (const EvalSample* s : picks) {
    const int h = std::min(kSamplesH - 50, kThumbW * s->rgb8.rows / std::max(1, s->rgb8.cols));
    cv::Mat input;
    cv::cvtColor(s->rgb8, input, cv::COLOR_RGB2BGR);
    if (!s->static_mask8.empty()) {
      cv::Mat tint = input.clone();
      tint.setTo(cv::Scalar(0, 0, 255), s->static_mask8 == 0);
      cv::addWeighted(input, 0.5, tint, 0.5, 0.0, input);
    }
    raster::RenderView view;
    view.camera = s->camera;
    view.T_c_w = s->T_w_c.inverse();
    const raster::RenderOutput& out = raster.forward(map, view);
    cv::Mat render(out.height, out.width, CV_32FC3, const_cast<float*>(out.color.data())), r8;
    render.convertTo(r8, CV_8UC3, 255.0);
    cv::cvtColor(r8, r8, cv::COLOR_RGB2BGR);
    const int y = panel.y + 30;
    cv::resize(input, img(cv::Rect(x, y, kThumbW, h)), cv::Size(kThumbW, h));
    cv::resize(r8, img(cv::Rect(x + kThumbW, y, kThumbW, h)), cv::Size(kThumbW, h));
    text(img, fmt::format("t = {:.2f} s", s->t_s), {x, y + h + 16}, 0.4);
    x += 2 * kThumbW;
  }
  if (picks.empty()) text(img, "no sampled frames (--eval-every 0)", {panel.x + 10, panel.y + 50});
}

}  // namespace

Status write_run_report_png(const std::filesystem::path& path, const Trajectory& ground_truth,
                            const Trajectory& estimate, const std::vector<StateMark>& states,
                            const std::vector<EvalSample>& samples, const GaussianMap& map,
                            const raster::RasterConfig& raster, Executor& ex) {
  cv::Mat img(kPanelH + kSamplesH, 2 * kPanelW, CV_8UC3, cv::Scalar(255, 255, 255));
  draw_trajectories(img, cv::Rect(0, 0, kPanelW, kPanelH), ground_truth, estimate);
  draw_error(img, cv::Rect(kPanelW, 0, kPanelW, kPanelH), ground_truth, estimate, states);
  draw_samples(img, cv::Rect(0, kPanelH, 2 * kPanelW, kSamplesH), samples, map, raster, ex);
  try {
    if (!cv::imwrite(path.string(), img)) {
      return Error{ErrorCode::kIoError, "cannot write " + path.string()};
    }
  } catch (const cv::Exception& e) {
    return Error{ErrorCode::kIoError, "cannot write " + path.string() + ": " + e.what()};
  }
  return std::nullopt;
}

}  // namespace splatmap::cli
