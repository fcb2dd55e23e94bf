#pragma once
// Mapping loss terms and their gradients (GS-SLAM mapping objective):
//   L_img = 1/P sum_u w(u) [ color_weight * 1/3 sum_c |C_c(u) - C*_c(u)|
//                            + depth_weight * [D*(u) valid] |D(u) - O(u) D*(u)| ]
// over the P rendered pixels u (w = the keyframe's mask, M_map or M_back, C/D/O the render's
// colour, alpha-blended depth and opacity, C*/D* the keyframe). GS-SLAM compares D itself with D*;
// since D = O * (expected depth D / O), that pulls surfaces behind the observed one wherever O < 1
// (2 % too far at O = 0.98: measured as drift on the synthetic room). |D - O D*| = O |D/O - D*|
// is the normalised depth error weighted by coverage: unbiased, and finite where O -> 0. The
// isotropy regulariser of the footprint
//   L_iso = 1/|A| sum_{i in A} 1/2 |s_ia - s_ib|,  s = exp(log_scale) in metres,
// with a, b the two largest axes of Gaussian i (the smallest is a surfel's thickness and stays
// free: penalising it would inflate the flat seeds into blobs), over the set A of Gaussians visible
// in the render (so invisible Gaussians get no gradient and the sparse Adam leaves them alone).
// d|x|/dx is taken as sign(x) (0 at 0).

#include <cstdint>
#include <span>
#include <vector>

#include "core/frame/processed_frame.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

struct ImageLossWeights {
  float color = 0.0f;  ///< weight of the colour L1 term
  float depth = 0.0f;  ///< weight of the depth L1 term, per metre
};

/// L_img of `render` against `frame` (same size) with per-pixel weights `mask` ([H, W] CV_32FC1:
/// M_map of a window keyframe, M_back of a history one) over `pixel_ids` (empty = all). Writes
/// dL_img/dC to v_color [H, W, 3], dL_img/dD to v_depth [H, W] and dL_img/dO to v_alpha [H, W] at
/// those pixels only (the caller zeroes the rest). Returns L_img.
double image_loss(const raster::RenderOutput& render, const ProcessedFrame& frame,
                  const cv::Mat& mask, std::span<const int32_t> pixel_ids,
                  const ImageLossWeights& weights,
                  float* v_color,   // [H, W, 3]
                  float* v_depth,   // [H, W]
                  float* v_alpha);  // [H, W]

/// Returns weight * L_iso over the Gaussians with active[i] != 0 (0 when none is active) and,
/// when v_log_scales is not null, adds weight * dL_iso/dlog_scale to it.
double isotropy_loss(const GaussianMap& map, std::span<const uint8_t> active,  // [N]
                     double weight,
                     std::vector<float>* v_log_scales);  // [N, 3] or null

/// Render colour as 8-bit RGB (for PSNR / SSIM): out [H, W] CV_8UC3.
void render_to_rgb8(const raster::RenderOutput& render, cv::Mat& out);

}  // namespace splatmap
