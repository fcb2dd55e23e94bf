#include "core/mapping/map_expansion.hpp"

#include <cmath>

namespace splatmap {
namespace {

constexpr uint8_t kSkip = 255;  // skip-mask value of a pixel the map already explains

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
                            const ExpansionThresholds& thresholds, cv::Mat& skip) {
  SPLATMAP_CHECK(render.width == frame.width() && render.height == frame.height(),
                 "expansion_skip_mask: render and frame sizes differ");
  SPLATMAP_CHECK(render.alpha.size() == static_cast<size_t>(render.width) * render.height,
                 "expansion_skip_mask: render must cover the full frame");
  skip.create(frame.height(), frame.width(), CV_8UC1);
  int64_t to_seed = 0;
  for (int y = 0; y < frame.height(); ++y) {
    const float* rgb = frame.rgb.ptr<float>(y);
    const float* depth = frame.depth_m.ptr<float>(y);
    const float* weight = frame.weight.ptr<float>(y);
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

int64_t seed_keyframe(const Keyframe& keyframe, const DepthSeedingConfig& seeding,
                      const cv::Mat& skip, GaussianMap& map) {
  return seed_gaussians_from_depth(to_rgbd_frame(keyframe.frame), keyframe.T_w_c, seeding,
                                   keyframe.id, map, skip);
}

}  // namespace splatmap
