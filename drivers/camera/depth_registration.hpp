#pragma once
// Depth-to-colour registration for cameras whose depth node is not registered to the colour
// node: each depth pixel is back-projected with the depth camera's intrinsics, moved by the
// extrinsics T_c_d (depth camera to colour camera) and projected into the colour image; where
// several land on one colour pixel the nearest wins (z-buffer). Colour pixels no depth pixel
// reaches stay 0 (invalid). Each point lands on the nearest colour pixel, its depth moved to that
// pixel's centre along the local surface plane (from its neighbours' warps), so the rounding adds
// no error on planar surfaces.

#include <opencv2/core.hpp>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"

namespace splatmap::camera {

/// depth_m: [H_d, W_d] CV_32FC1 metres (0 = invalid) in the depth camera; out: [H_c, W_c]
/// CV_32FC1 in the colour camera (reused when the size matches). Distortion is not modelled
/// (both cameras are taken as undistorted pinholes).
void register_depth_to_color(const cv::Mat& depth_m, const PinholeCamera& depth_camera,
                             const PinholeCamera& color_camera, const SE3& T_c_d,
                             cv::Mat& out_depth_m);

}  // namespace splatmap::camera
