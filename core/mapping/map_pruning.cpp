#include "core/mapping/map_pruning.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/executor.hpp"

namespace splatmap {
namespace {

constexpr int kNeighbourRadius = 1;  // observed depth is taken over a (2r+1)^2 neighbourhood

/// A window keyframe reduced to what the free-space test needs.
struct FreeSpaceView {
  Eigen::Matrix3f R_c_w;
  Eigen::Vector3f t_c_w;
  float fx, fy, cx, cy;
  int width, height;
  const cv::Mat* depth_m;  // [H, W] CV_32FC1, 0 = invalid
  const cv::Mat* weight;   // [H, W] CV_32FC1 M_map, 0 = masked
};

FreeSpaceView make_view(const Keyframe& kf) {
  const SE3 T_c_w = kf.T_w_c.inverse();
  const PinholeCamera& cam = kf.frame.camera;
  return {T_c_w.rotation_matrix().cast<float>(),
          T_c_w.translation().cast<float>(),
          static_cast<float>(cam.fx),
          static_cast<float>(cam.fy),
          static_cast<float>(cam.cx),
          static_cast<float>(cam.cy),
          kf.frame.width(),
          kf.frame.height(),
          &kf.frame.depth_m,
          &kf.map_mask()};
}

/// True when `p_w` lies in observed free space of `view` (see the header).
bool in_free_space(const FreeSpaceView& view, const Eigen::Vector3f& p_w,
                   const PruneThresholds& t) {
  const Eigen::Vector3f p_c = view.R_c_w * p_w + view.t_c_w;
  if (!(p_c.z() >= t.near_m)) return false;
  const int u = static_cast<int>(std::lround(view.fx * p_c.x() / p_c.z() + view.cx));
  const int v = static_cast<int>(std::lround(view.fy * p_c.y() / p_c.z() + view.cy));
  if (u < kNeighbourRadius || v < kNeighbourRadius || u >= view.width - kNeighbourRadius ||
      v >= view.height - kNeighbourRadius) {
    return false;
  }
  float d_min = INFINITY;
  for (int dv = -kNeighbourRadius; dv <= kNeighbourRadius; ++dv) {
    const float* depth = view.depth_m->ptr<float>(v + dv);
    const float* weight = view.weight->ptr<float>(v + dv);
    for (int du = -kNeighbourRadius; du <= kNeighbourRadius; ++du) {
      const float d = depth[u + du];
      if (!(d > 0.0f) || !(weight[u + du] > 0.0f)) return false;  // unknown: no vote
      d_min = std::min(d_min, d);
    }
  }
  return p_c.z() < d_min - t.free_space_m;
}

}  // namespace

PruneCounts mark_prunable(const GaussianMap& map, const std::deque<Keyframe>& window,
                          const PruneThresholds& thresholds, Executor& ex,
                          std::vector<uint8_t>& keep, std::vector<uint32_t>& votes) {
  SPLATMAP_CHECK(thresholds.free_space_votes >= 1, "mark_prunable: free_space_votes >= 1");
  const size_t n = map.size();
  keep.assign(n, 1);
  votes.assign(n, 0);
  std::vector<FreeSpaceView> views;
  views.reserve(window.size());
  for (const Keyframe& kf : window) views.push_back(make_view(kf));
  const int needed =
      std::min<int>(thresholds.free_space_votes, std::max<int>(1, static_cast<int>(views.size())));
  const float min_logit = logit(thresholds.min_opacity);
  const float max_log_scale = std::log(thresholds.max_scale_m);
  const std::span<const float> means = map.means();
  const std::span<const float> log_s = map.log_scales();
  const std::span<const float> logits = map.opacity_logits();
  // keep: 1 = keep, 0 = transparent, 2 = oversized, 3 = floater (turned into 0/1 below).
  constexpr uint8_t kOversized = 2, kFloater = 3;
  parallel_for(ex, static_cast<int64_t>(n), [&](int64_t ii) {
    const size_t i = static_cast<size_t>(ii);
    if (logits[i] < min_logit) {
      keep[i] = 0;
      return;
    }
    const float ls = std::max({log_s[3 * i], log_s[3 * i + 1], log_s[3 * i + 2]});
    if (ls > max_log_scale) {
      keep[i] = kOversized;
      return;
    }
    const Eigen::Vector3f p_w(means[3 * i], means[3 * i + 1], means[3 * i + 2]);
    for (const FreeSpaceView& view : views) votes[i] += in_free_space(view, p_w, thresholds);
    if (votes[i] >= static_cast<uint32_t>(needed)) keep[i] = kFloater;
  });
  PruneCounts counts;
  for (uint8_t& k : keep) {
    counts.transparent += k == 0;
    counts.oversized += k == kOversized;
    counts.floaters += k == kFloater;
    if (k != 1) k = 0;
  }
  return counts;
}

}  // namespace splatmap
