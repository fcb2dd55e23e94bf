#pragma once
// Image pyramid and per-level lookup tables of the coarse tracker (internal to core/tracking):
// 2x2 downsampling of intensity, depth and weight, the current frame's valid points, and the
// model's vertex / normal / intensity-gradient maps.

#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.hpp"

namespace splatmap::coarse {

/// Points are processed in blocks of this many (SIMD-friendly fixed-size arrays).
inline constexpr int kPointBlock = 16;

/// The current-frame pixels with valid depth and non-zero weight, back-projected, as arrays
/// padded with weight-0 entries to a multiple of kPointBlock.
struct FramePoints {
  std::vector<float> x, y, z;  ///< p_c, camera frame, metres
  std::vector<float> gray;     ///< I_c(p)
  std::vector<float> gx, gy;   ///< grad I_c(p), central differences, per pixel of this level
  std::vector<float> weight;   ///< weight mask at p, (0, 1]; 0 on the padding
  int count = 0;               ///< points before the padding
  int padded() const { return (count + kPointBlock - 1) / kPointBlock * kPointBlock; }
};

/// Model depth and normal at a pixel (model camera frame; the vertex is the pixel back-projected
/// at z). z == 0: no model surface there; normal all zero: no normal (border, hole, depth jump).
struct GeoTexel {
  float z;
  float nx, ny, nz;
};

/// Model intensity and its gradient (per pixel of this level) at a pixel. ok = 1 where the
/// gradient is defined at this pixel and at its right, lower and lower-right neighbours (the
/// 2x2 block a bilinear sample reads); a gradient is defined where the pixel and its
/// 4-neighbours have model depth (it is not taken across the render's edge).
struct PhotoTexel {
  float gray, gx, gy, ok;
};

/// out = 2x2 block average of `in` ([H, W] CV_32FC1 -> [H/2, W/2], floor).
void downsample_average(const cv::Mat& in, cv::Mat& out);

/// out = average of the valid (> 0) depths of each 2x2 block when they agree within
/// `max_spread_m` (max - min), else 0 (invalid). [H, W] CV_32FC1 -> [H/2, W/2].
void downsample_depth(const cv::Mat& in, float max_spread_m, cv::Mat& out);

/// out = minimum of each 2x2 block. [H, W] CV_32FC1 -> [H/2, W/2].
void downsample_min(const cv::Mat& in, cv::Mat& out);

/// Refills `out` with the pixels of valid depth and weight > 0, in row-major order. Returns
/// their count. All images [H, W] CV_32FC1 at `camera`'s size.
int collect_frame_points(const cv::Mat& depth_m, const cv::Mat& gray, const cv::Mat& weight,
                         const PinholeCamera& camera, FramePoints& out);

/// Fills `geo` and `photo` ([H * W], row-major) from the model's depth and intensity. Normals by
/// central differences of back-projected vertices, oriented towards the camera, invalid where a
/// 4-neighbour is missing or differs from the centre depth by more than `max_depth_jump_m`.
void build_model_maps(const cv::Mat& depth_m, const cv::Mat& gray, const PinholeCamera& camera,
                      float max_depth_jump_m, std::vector<GeoTexel>& geo,
                      std::vector<PhotoTexel>& photo);

}  // namespace splatmap::coarse
