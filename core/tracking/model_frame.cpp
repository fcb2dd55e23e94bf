#include "core/tracking/model_frame.hpp"

#include "core/common/check.hpp"

namespace splatmap {

namespace {
// Luma weights of the intensity (ITU-R BT.601, as ProcessedFrame::gray).
constexpr float kLumaR = 0.299f;
constexpr float kLumaG = 0.587f;
constexpr float kLumaB = 0.114f;
}  // namespace

void make_model_frame(const raster::RenderOutput& render, const PinholeCamera& camera,
                      const SE3& T_w_m, float min_alpha, ModelFrame& out) {
  const int w = render.width;
  const int h = render.height;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  SPLATMAP_CHECK(w == camera.width && h == camera.height,
                 "make_model_frame: render size differs from the camera's");
  SPLATMAP_CHECK(
      render.color.size() == 3 * n && render.depth.size() == n && render.alpha.size() == n,
      "make_model_frame: render must be a full image");
  out.camera = camera;
  out.T_w_m = T_w_m;
  out.gray.create(h, w, CV_32FC1);
  out.depth_m.create(h, w, CV_32FC1);
  out.alpha.create(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y) {
    const size_t row = static_cast<size_t>(y) * static_cast<size_t>(w);
    const float* color = render.color.data() + 3 * row;  // [W, 3]
    const float* depth = render.depth.data() + row;      // [W]
    const float* alpha = render.alpha.data() + row;      // [W]
    float* gray_out = out.gray.ptr<float>(y);
    float* depth_out = out.depth_m.ptr<float>(y);
    float* alpha_out = out.alpha.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const float o = alpha[x];
      const bool covered = o >= min_alpha && o > 0.0f;
      const float luma =
          kLumaR * color[3 * x] + kLumaG * color[3 * x + 1] + kLumaB * color[3 * x + 2];
      gray_out[x] = covered ? luma / o : luma;
      depth_out[x] = covered ? depth[x] / o : 0.0f;
      alpha_out[x] = o;
    }
  }
}

}  // namespace splatmap
