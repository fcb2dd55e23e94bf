#pragma once
// One RGB-D observation as every stage sees it. Images are cv::Mat so that drivers can decode
// straight into them and buffers can be reused frame to frame (assign with copyTo / create).

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"

namespace splatmap {

struct RgbdFrame {
  int64_t index = 0;  ///< position in the source's stream, from 0 (skipped frames included)
  double t_s = 0.0;   ///< capture time, seconds (dataset clock or CLOCK_MONOTONIC)
  cv::Mat rgb;        ///< [H, W] CV_8UC3, channel order R, G, B
  cv::Mat depth_m;    ///< [H, W] CV_32FC1, metres along the optical axis; 0 or NaN = invalid
  cv::Mat
      mask;  ///< optional [H, W] CV_8UC1 semantic/dynamic mask (non-zero = masked); empty = none
  /// optional [H, W] CV_8UC1, non-zero = no data: outside the sensor (the border undistortion
  /// leaves); colour there is not an observation, depth is 0. Empty = every pixel was sensed.
  cv::Mat no_data;
  PinholeCamera camera;  ///< intrinsics of rgb and depth (registered), distortion already removed
  std::optional<SE3> T_w_c_gt;  ///< ground-truth camera-to-world pose, when the source has one

  int width() const { return rgb.cols; }
  int height() const { return rgb.rows; }
};

/// Checks the invariants above (types, matching sizes, camera size); the error says which failed.
Status validate_frame(const RgbdFrame& frame);

}  // namespace splatmap
