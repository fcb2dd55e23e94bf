#pragma once
// The map as the coarse tracker sees it: intensity, depth, opacity and normals rendered at a
// reference pose (the predicted pose, or a keyframe's pose during recovery).

#include <opencv2/core.hpp>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "core/raster/rasterizer.hpp"

namespace splatmap {

struct ModelFrame {
  PinholeCamera camera;  ///< intrinsics of the render
  SE3 T_w_m;             ///< camera-to-world pose the map was rendered at
  cv::Mat gray;          ///< [H, W] CV_32FC1 rendered intensity, C / O where O >= min_alpha
  cv::Mat depth_m;       ///< [H, W] CV_32FC1 rendered depth D / O where O >= min_alpha, else 0
  cv::Mat alpha;         ///< [H, W] CV_32FC1 accumulated opacity O
};

/// Fills `out` from a full-image render (buffers reused when sizes match). Depth and intensity
/// are normalised by opacity (the expected depth and intensity of the covered part) where the
/// opacity reaches `min_alpha`: colour is composited over black, so unnormalised, a partly
/// covered map edge renders darker than the surface, and the photometric term pulls the pose
/// toward that fringe (measured with `splatmap run --oracle-poses`: the photometric-only
/// tracking bias against a map posed at the ground truth dropped from 2.9 to 2.0 mm along x).
void make_model_frame(const raster::RenderOutput& render, const PinholeCamera& camera,
                      const SE3& T_w_m, float min_alpha, ModelFrame& out);

}  // namespace splatmap
