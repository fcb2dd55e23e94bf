#include "core/mapping/map_expansion.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/common/check.hpp"

namespace splatmap {
namespace {

constexpr uint8_t kSkip = 255;  // skip-mask value of a pixel the map already explains
// Seeding depth smoothing: a bilateral filter on inverse depth (a plane is linear in inverse depth
// over the image, so a symmetric kernel leaves it exact; Kinect-like noise is about constant in
// inverse depth), 5 px wide, spatial sigma 2 px.
constexpr int kSmoothingRadiusPx = 2;
constexpr double kSmoothingSigmaPx = 2.0;

/// True when the render explains pixel p (index y * W + x) with observed depth d_obs > 0.
bool render_explains(const raster::RenderOutput& r, const float* rgb_obs, float d_obs, int p,
                     const ExpansionThresholds& t) {
  const float alpha = r.alpha[p];
  if (!(alpha >= t.min_alpha)) return false;             // hole
  const float d_render = r.depth[p] / alpha;             // expected depth of the blended surface
  if (d_obs < d_render - t.depth_error_m) return false;  // new surface in front
  if (std::abs(d_obs - d_render) > t.depth_error_m) return true;  // render in front: pruning's
  const float* c = &r.color[3 * static_cast<size_t>(p)];
  const float color_err =
      (std::abs(c[0] - rgb_obs[0]) + std::abs(c[1] - rgb_obs[1]) + std::abs(c[2] - rgb_obs[2])) /
      3.0f;
  return color_err <= t.color_error;
}

}  // namespace

int64_t expansion_skip_mask(const raster::RenderOutput& render, const ProcessedFrame& frame,
                            const cv::Mat& mask, const ExpansionThresholds& thresholds,
                            cv::Mat& skip) {
  SPLATMAP_CHECK(mask.type() == CV_32FC1 && mask.size() == frame.rgb.size(),
                 "expansion_skip_mask: mask differs from the frame");
  SPLATMAP_CHECK(render.width == frame.width() && render.height == frame.height(),
                 "expansion_skip_mask: render and frame sizes differ");
  SPLATMAP_CHECK(render.alpha.size() == static_cast<size_t>(render.width) * render.height,
                 "expansion_skip_mask: render must cover the full frame");
  skip.create(frame.height(), frame.width(), CV_8UC1);
  int64_t to_seed = 0;
  for (int y = 0; y < frame.height(); ++y) {
    const float* rgb = frame.rgb.ptr<float>(y);
    const float* depth = frame.depth_m.ptr<float>(y);
    const float* weight = mask.ptr<float>(y);
    uint8_t* out = skip.ptr<uint8_t>(y);
    for (int x = 0; x < frame.width(); ++x) {
      const int p = y * frame.width() + x;
      const bool seed = weight[x] > 0.0f && depth[x] > 0.0f &&
                        !render_explains(render, &rgb[3 * x], depth[x], p, thresholds);
      out[x] = seed ? 0 : kSkip;
      to_seed += seed;
    }
  }
  return to_seed;
}

/// Bilateral filter of inverse depth over valid pixels (holes neither take nor give a value):
/// out(p) = 1 / (sum_q w_pq / z_q / sum_q w_pq), w_pq = exp(-|p - q|^2 / 2 s_px^2
/// - (1/z_p - 1/z_q)^2 / 2 s_inv^2) over the (2 r + 1)^2 window; on the seeding grid only when
/// `stride` > 1 (see the header).
void smooth_depth_for_seeding(const cv::Mat& depth_m, double sigma_inv_m, cv::Mat& out, int stride,
                              const cv::Mat& skip) {
  stride = std::max(stride, 1);  // seeding's stride is validated (>= 1); `seeds` bounds-checks skip
  const int r = kSmoothingRadiusPx;
  float spatial[2 * kSmoothingRadiusPx + 1][2 * kSmoothingRadiusPx + 1];
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      spatial[dy + r][dx + r] = static_cast<float>(
          std::exp(-(dx * dx + dy * dy) / (2.0 * kSmoothingSigmaPx * kSmoothingSigmaPx)));
    }
  }
  const float k_range = static_cast<float>(-0.5 / (sigma_inv_m * sigma_inv_m));
  // A grid pixel is read by seeding when it or one of its 4 grid neighbours seeds.
  auto seeds = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < skip.cols && y < skip.rows && skip.ptr<uint8_t>(y)[x] == 0;
  };
  auto needed = [&](int x, int y) {
    return skip.empty() || seeds(x, y) || seeds(x - stride, y) || seeds(x + stride, y) ||
           seeds(x, y - stride) || seeds(x, y + stride);
  };
  if (stride > 1) {
    depth_m.copyTo(out);
  } else {
    out.create(depth_m.size(), CV_32FC1);
  }
  const int first = stride / 2;
  for (int y = first; y < depth_m.rows; y += stride) {
    const float* d = depth_m.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = first; x < depth_m.cols; x += stride) {
      if (stride > 1 && !needed(x, y)) continue;
      o[x] = 0.0f;
      if (!(d[x] > 0.0f)) continue;
      const float inv = 1.0f / d[x];
      float sum_w = 0.0f, sum = 0.0f;
      for (int yy = std::max(0, y - r); yy <= std::min(depth_m.rows - 1, y + r); ++yy) {
        const float* dn = depth_m.ptr<float>(yy);
        for (int xx = std::max(0, x - r); xx <= std::min(depth_m.cols - 1, x + r); ++xx) {
          if (!(dn[xx] > 0.0f)) continue;
          const float diff = 1.0f / dn[xx] - inv;
          const float w = spatial[yy - y + r][xx - x + r] * std::exp(k_range * diff * diff);
          sum_w += w;
          sum += w / dn[xx];
        }
      }
      o[x] = 1.0f / (sum / sum_w);  // sum_w >= 1 (the pixel itself)
    }
  }
}

int64_t seed_keyframe(const Keyframe& keyframe, const DepthSeedingConfig& seeding,
                      const cv::Mat& skip, GaussianMap& map, double smoothing_inv_m) {
  RgbdFrame f = to_rgbd_frame(keyframe.frame);
  cv::compare(keyframe.expand_mask(), 0.5, f.mask, cv::CMP_LT);  // M_expand (dynamic_masks.hpp)
  if (smoothing_inv_m > 0.0) {
    cv::Mat smoothed;
    smooth_depth_for_seeding(f.depth_m, smoothing_inv_m, smoothed, seeding.pixel_stride, skip);
    f.depth_m = smoothed;
  }
  return seed_gaussians_from_depth(f, keyframe.T_w_c, seeding, keyframe.id, map, skip);
}

namespace {

/// Row-wise nearest valid depth: out(y, x) = depth of the closest valid pixel in row y (0 if
/// the row has none). `left` is scratch, one entry per column.
void fill_rows_nearest(const cv::Mat& depth, cv::Mat& out, std::vector<int>& left) {
  out.create(depth.size(), CV_32FC1);
  left.resize(static_cast<size_t>(depth.cols));
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    float* o = out.ptr<float>(y);
    int last = -1;  // left to right: the last valid column so far
    for (int x = 0; x < depth.cols; ++x) {
      if (d[x] > 0.0f) last = x;
      left[static_cast<size_t>(x)] = last;
      o[x] = last >= 0 ? d[last] : 0.0f;
    }
    int next = -1;  // right to left: take the next valid column when it is nearer
    for (int x = depth.cols - 1; x >= 0; --x) {
      if (d[x] > 0.0f) next = x;
      const int l = left[static_cast<size_t>(x)];
      if (next >= 0 && (l < 0 || next - x < x - l)) o[x] = d[next];
    }
  }
}

}  // namespace

int64_t seed_missing_depth(const Keyframe& keyframe, const DepthSeedingConfig& seeding,
                           const raster::RenderOutput* render, float min_alpha, GaussianMap& map) {
  const ProcessedFrame& f = keyframe.frame;
  RgbdFrame filled = to_rgbd_frame(f);
  std::vector<int> left;
  fill_rows_nearest(f.depth_m, filled.depth_m, left);
  cv::Mat skip(f.height(), f.width(), CV_8UC1);
  int64_t to_seed = 0;
  for (int y = 0; y < f.height(); ++y) {
    const float* depth = f.depth_m.ptr<float>(y);
    const float* weight = keyframe.expand_mask().ptr<float>(y);
    const float* proxy = filled.depth_m.ptr<float>(y);
    uint8_t* out = skip.ptr<uint8_t>(y);
    for (int x = 0; x < f.width(); ++x) {
      const size_t p = static_cast<size_t>(y) * f.width() + x;
      const bool hole = render == nullptr || render->alpha[p] < min_alpha;
      const bool seed = depth[x] <= 0.0f && proxy[x] > 0.0f && weight[x] > 0.0f && hole;
      out[x] = seed ? 0 : kSkip;
      to_seed += seed;
    }
  }
  if (to_seed == 0) return 0;
  const size_t before = map.size();
  DepthSeedingConfig guessed = seeding;
  guessed.surfels = false;  // a guessed depth has no surface orientation
  const int64_t added =
      seed_gaussians_from_depth(filled, keyframe.T_w_c, guessed, keyframe.id, map, skip);
  std::fill(map.stats().depth_guessed.begin() + static_cast<std::ptrdiff_t>(before),
            map.stats().depth_guessed.end(), uint8_t{1});
  return added;
}

}  // namespace splatmap
