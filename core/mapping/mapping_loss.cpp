#include "core/mapping/mapping_loss.hpp"

#include <cmath>

namespace splatmap {
namespace {

inline float sign(float x) { return x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : 0.0f); }

/// Loss of pixel p (index y * W + x); writes its gradients, scaled by inv_p = 1 / P.
inline double pixel_loss(const raster::RenderOutput& r, const float* rgb, const float* depth,
                         const float* weight, int32_t p, const ImageLossWeights& w, float inv_p,
                         float* v_color, float* v_depth, float* v_alpha) {
  const float wp = weight[p];
  const float* c = &r.color[3 * static_cast<size_t>(p)];
  const float* c_obs = &rgb[3 * static_cast<size_t>(p)];
  double loss = 0.0;
  if (wp > 0.0f) {
    const float kc = wp * w.color / 3.0f;
    for (int k = 0; k < 3; ++k) {
      const float e = c[k] - c_obs[k];
      loss += kc * std::abs(e);
      v_color[3 * p + k] = kc * inv_p * sign(e);
    }
    const float d_obs = depth[p];
    if (d_obs > 0.0f) {
      const float e = r.depth[p] - r.alpha[p] * d_obs;  // = O (D / O - D*)
      loss += wp * w.depth * std::abs(e);
      const float g = wp * w.depth * inv_p * sign(e);
      v_depth[p] = g;
      v_alpha[p] = -g * d_obs;
    } else {
      v_depth[p] = v_alpha[p] = 0.0f;
    }
  } else {
    for (int k = 0; k < 3; ++k) v_color[3 * p + k] = 0.0f;
    v_depth[p] = v_alpha[p] = 0.0f;
  }
  return loss;
}

}  // namespace

double image_loss(const raster::RenderOutput& render, const ProcessedFrame& frame,
                  const cv::Mat& mask, std::span<const int32_t> pixel_ids,
                  const ImageLossWeights& weights, float* v_color, float* v_depth, float* v_alpha) {
  SPLATMAP_CHECK(render.width == frame.width() && render.height == frame.height(),
                 "image_loss: render and frame sizes differ");
  SPLATMAP_CHECK(
      frame.rgb.isContinuous() && frame.depth_m.isContinuous() && mask.isContinuous() &&
          mask.type() == CV_32FC1 && mask.size() == frame.rgb.size(),
      "image_loss: frame images and mask must be continuous, the mask CV_32FC1 of frame size");
  const float* rgb = frame.rgb.ptr<float>();
  const float* depth = frame.depth_m.ptr<float>();
  const float* weight = mask.ptr<float>();
  const int32_t total = render.width * render.height;
  const int32_t count = pixel_ids.empty() ? total : static_cast<int32_t>(pixel_ids.size());
  if (count == 0) return 0.0;
  const float inv_p = 1.0f / static_cast<float>(count);
  double sum = 0.0;
  for (int32_t k = 0; k < count; ++k) {
    const int32_t p = pixel_ids.empty() ? k : pixel_ids[static_cast<size_t>(k)];
    sum += pixel_loss(render, rgb, depth, weight, p, weights, inv_p, v_color, v_depth, v_alpha);
  }
  return sum / count;
}

double isotropy_loss(const GaussianMap& map, std::span<const uint8_t> active, double weight,
                     std::vector<float>* v_log_scales) {
  const size_t n = map.size();
  SPLATMAP_CHECK(active.size() == n && (v_log_scales == nullptr || v_log_scales->size() == 3 * n),
                 "isotropy_loss: arrays not sized to the map");
  size_t count = 0;
  for (uint8_t a : active) count += a != 0;
  if (count == 0 || weight == 0.0) return 0.0;
  const float k = static_cast<float>(weight / (2.0 * static_cast<double>(count)));
  const std::span<const float> log_s = map.log_scales();
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (active[i] == 0) continue;
    // The two largest axes (the footprint); the smallest, a surfel's thickness, is free.
    const float* l = &log_s[3 * i];
    const int small = (l[0] <= l[1] && l[0] <= l[2]) ? 0 : (l[1] <= l[2] ? 1 : 2);
    const int a = small == 0 ? 1 : 0;
    const int b = small == 2 ? 1 : 2;
    const float sa = std::exp(l[a]), sb = std::exp(l[b]);
    // sum_{j in {a, b}} |s_j - (s_a + s_b) / 2| = |s_a - s_b|.
    sum += std::abs(sa - sb);
    if (v_log_scales == nullptr) continue;
    const float sgn = sign(sa - sb);
    (*v_log_scales)[3 * i + a] += k * sgn * sa;  // chain rule ds/dlog_s = s
    (*v_log_scales)[3 * i + b] -= k * sgn * sb;
  }
  return weight * sum / (2.0 * static_cast<double>(count));
}

void render_to_rgb8(const raster::RenderOutput& render, cv::Mat& out) {
  cv::Mat(render.height, render.width, CV_32FC3, const_cast<float*>(render.color.data()))
      .convertTo(out, CV_8UC3, 255.0);
}

}  // namespace splatmap
