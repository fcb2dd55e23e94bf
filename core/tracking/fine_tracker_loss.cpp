// Fine tracking stage, images and losses: the half-resolution level, the reliable-Gaussian
// selection, and the per-pixel loss with its outlier rejection and gradient (see
// fine_tracker.hpp; the optimisation loop is in fine_tracker.cpp).

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/check.hpp"
#include "core/tracking/fine_tracker.hpp"

namespace splatmap {
namespace {

/// Loss reported when no render ran or no pixel was usable (as in fine_tracker.cpp).
constexpr double kNoLoss = std::numeric_limits<double>::infinity();

/// A 2x2 block whose valid depths spread more than this (relative to the nearest) spans a depth
/// edge; its half-resolution depth is left invalid rather than blended across the edge.
constexpr float kMaxBlockDepthSpreadRel = 0.1f;

float sign(float x) { return static_cast<float>((x > 0.0f) - (x < 0.0f)); }

/// Half-resolution depth of a 2x2 block: the mean of its valid samples (the block centre's depth
/// on a smooth surface, unlike any single sample), 0 if none is valid or they span an edge.
float block_depth(float d00, float d01, float d10, float d11) {
  float sum = 0.0f, lo = std::numeric_limits<float>::max(), hi = 0.0f;
  int n = 0;
  for (const float d : {d00, d01, d10, d11}) {
    if (!(d > 0.0f)) continue;
    sum += d;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    ++n;
  }
  if (n == 0 || hi - lo > kMaxBlockDepthSpreadRel * lo) return 0.0f;
  return sum / static_cast<float>(n);
}

}  // namespace

void FineTracker::update_grid(Level& level) const {
  const int w = level.camera.width, h = level.camera.height;
  if (level.grid_width == w && level.grid_height == h) return;
  level.pixel_ids = raster::strided_pixels(w, h, config_.pixel_stride);
  level.grid_width = w;
  level.grid_height = h;
}

void FineTracker::make_half_level(const ProcessedFrame& frame) {
  half_.camera = frame.camera.scaled(1);
  const int w = half_.camera.width, h = half_.camera.height;
  half_.rgb.create(h, w, CV_32FC3);
  half_.depth_m.create(h, w, CV_32FC1);
  half_.weight.create(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* rgb0 = frame.rgb.ptr<cv::Vec3f>(2 * y);
    const cv::Vec3f* rgb1 = frame.rgb.ptr<cv::Vec3f>(2 * y + 1);
    const float* d0 = frame.depth_m.ptr<float>(2 * y);
    const float* d1 = frame.depth_m.ptr<float>(2 * y + 1);
    const float* w0 = frame.weight.ptr<float>(2 * y);
    const float* w1 = frame.weight.ptr<float>(2 * y + 1);
    cv::Vec3f* rgb = half_.rgb.ptr<cv::Vec3f>(y);
    float* depth = half_.depth_m.ptr<float>(y);
    float* weight = half_.weight.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const int a = 2 * x, b = 2 * x + 1;
      rgb[x] = 0.25f * (rgb0[a] + rgb0[b] + rgb1[a] + rgb1[b]);
      depth[x] = block_depth(d0[a], d0[b], d1[a], d1[b]);
      // A block touching a masked pixel is masked.
      weight[x] = std::min(std::min(w0[a], w0[b]), std::min(w1[a], w1[b]));
    }
  }
}

void FineTracker::select_reliable(const GaussianMap& map, const SE3& T_c_w) {
  reliable_ids_.clear();
  reliable_ids_.reserve(map.size());
  const Eigen::Matrix3f R = T_c_w.rotation_matrix().cast<float>();
  const Eigen::Vector3f t = T_c_w.translation().cast<float>();
  const PinholeCamera& cam = full_.camera;
  const std::span<const float> means = map.means();  // [N, 3]
  const float eps = static_cast<float>(config_.reliable_depth_eps_m);
  for (size_t i = 0; i < map.size(); ++i) {
    const Eigen::Vector3f p_c =
        R * Eigen::Vector3f(means[3 * i], means[3 * i + 1], means[3 * i + 2]) + t;
    if (!(p_c.z() > 0.0f)) continue;
    // Nearest pixel centre (pixel centres at integers); inside iff u in [-0.5, W - 0.5).
    const double u = cam.fx * p_c.x() / p_c.z() + cam.cx + 0.5;
    const double v = cam.fy * p_c.y() / p_c.z() + cam.cy + 0.5;
    if (!(u >= 0.0 && v >= 0.0 && u < cam.width && v < cam.height)) continue;
    const float d_obs = full_.depth_m.at<float>(static_cast<int>(v), static_cast<int>(u));
    if (d_obs > 0.0f && std::abs(p_c.z() - d_obs) < eps) {
      reliable_ids_.push_back(static_cast<int32_t>(i));
    }
  }
}

FineTracker::LossStats FineTracker::pixel_losses(const raster::RenderOutput& out,
                                                 const Level& level) {
  const std::vector<int32_t>& ids = level.pixel_ids;
  const auto* obs_rgb = level.rgb.ptr<float>();  // [H, W, 3]
  const auto* obs_depth = level.depth_m.ptr<float>();
  const auto* obs_weight = level.weight.ptr<float>();
  const float cw = static_cast<float>(config_.color_weight) / 3.0f;
  const float dw = 1.0f - static_cast<float>(config_.color_weight);
  const float min_alpha = static_cast<float>(config_.min_alpha);
  loss_.resize(ids.size());
  loss_sorted_.clear();
  loss_sorted_.reserve(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    const auto p = static_cast<size_t>(ids[i]);
    const float d_obs = obs_depth[p], wt = obs_weight[p];
    loss_[i] = -1.0f;  // not usable
    if (!(d_obs > 0.0f) || !(wt > 0.0f) || !(out.alpha[p] >= min_alpha)) continue;
    const float* c = &out.color[3 * p];
    const float* o = &obs_rgb[3 * p];
    const float color_l1 = std::abs(c[0] - o[0]) + std::abs(c[1] - o[1]) + std::abs(c[2] - o[2]);
    loss_[i] = wt * (cw * color_l1 + dw * std::abs(out.depth[p] - d_obs));
    loss_sorted_.push_back(loss_[i]);
  }
  LossStats stats;
  stats.mean = kNoLoss;
  if (loss_sorted_.empty()) return stats;
  const auto mid = loss_sorted_.begin() + static_cast<std::ptrdiff_t>(loss_sorted_.size() / 2);
  std::nth_element(loss_sorted_.begin(), mid, loss_sorted_.end());
  stats.threshold = config_.outlier_median_factor * static_cast<double>(*mid);
  double sum = 0.0;
  for (const float l : loss_) {
    if (l < 0.0f || l > stats.threshold) continue;
    sum += l;
    ++stats.count;
  }
  stats.mean = sum / static_cast<double>(stats.count);  // count >= 1: the median is an inlier
  return stats;
}

void FineTracker::pixel_gradients(const raster::RenderOutput& out, const Level& level,
                                  const LossStats& stats) {
  const size_t num_pixels = static_cast<size_t>(out.width) * static_cast<size_t>(out.height);
  v_color_.assign(3 * num_pixels, 0.0f);
  v_depth_.assign(num_pixels, 0.0f);
  const auto* obs_rgb = level.rgb.ptr<float>();  // [H, W, 3]
  const auto* obs_depth = level.depth_m.ptr<float>();
  const auto* obs_weight = level.weight.ptr<float>();
  const float inv_count = 1.0f / static_cast<float>(stats.count);
  const float cw = static_cast<float>(config_.color_weight) / 3.0f * inv_count;
  const float dw = (1.0f - static_cast<float>(config_.color_weight)) * inv_count;
  for (size_t i = 0; i < loss_.size(); ++i) {
    if (loss_[i] < 0.0f || loss_[i] > stats.threshold) continue;
    const auto p = static_cast<size_t>(level.pixel_ids[i]);
    const float wt = obs_weight[p];
    for (size_t k = 0; k < 3; ++k) {
      v_color_[3 * p + k] = wt * cw * sign(out.color[3 * p + k] - obs_rgb[3 * p + k]);
    }
    v_depth_[p] = wt * dw * sign(out.depth[p] - obs_depth[p]);
  }
}

}  // namespace splatmap
