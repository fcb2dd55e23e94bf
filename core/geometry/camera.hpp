#pragma once
// Pinhole camera with optional Brown-Conrady distortion (OpenCV order k1 k2 p1 p2 k3).

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>

#include "core/common/status.hpp"

namespace splatmap {

struct PinholeCamera {
  double fx = 525.0;                   ///< focal length x, pixels
  double fy = 525.0;                   ///< focal length y, pixels
  double cx = 319.5;                   ///< principal point x, pixels (pixel centres at integers)
  double cy = 239.5;                   ///< principal point y, pixels
  int width = 640;                     ///< image width, pixels
  int height = 480;                    ///< image height, pixels
  std::array<double, 5> distortion{};  ///< k1 k2 p1 p2 k3; all zero = no distortion

  bool has_distortion() const;
  /// Checks focal lengths, principal point and size; the error names the field.
  Status validate() const;

  /// Camera at pyramid level `level` (0 = this one): size halves per level (floor), and the
  /// intrinsics follow with pixel centres kept consistent: c' = (c + 0.5) * s - 0.5.
  /// Distortion coefficients are unchanged (they act on normalised coordinates).
  PinholeCamera scaled(int level) const;

  /// Pixel (u, v) of camera point p_c (z > 0), ignoring distortion.
  Eigen::Vector2d project(const Eigen::Vector3d& p_c) const {
    return {fx * p_c.x() / p_c.z() + cx, fy * p_c.y() / p_c.z() + cy};
  }
  /// Camera point at pixel (u, v) with depth z along the optical axis, ignoring distortion.
  Eigen::Vector3d backproject(double u, double v, double depth_m) const {
    return {(u - cx) / fx * depth_m, (v - cy) / fy * depth_m, depth_m};
  }
  cv::Matx33d K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
};

/// Removes lens distortion from colour and depth, keeping the same K (the output camera is the
/// input with zero distortion). Remap tables are built once, at construction.
class Undistorter {
 public:
  explicit Undistorter(const PinholeCamera& camera);

  const PinholeCamera& output_camera() const { return out_camera_; }
  /// Bilinear resampling; pixels that map outside the source become black.
  void undistort_color(const cv::Mat& rgb_in, cv::Mat& rgb_out) const;
  /// Nearest-neighbour resampling so depths are never blended across edges; outside = 0 (invalid).
  void undistort_depth(const cv::Mat& depth_in, cv::Mat& depth_out) const;
  /// [H, W] CV_8UC1: 255 at output pixels whose source lies outside the sensor (colour there is
  /// black, or blended with black, and depth is 0: no data), 0 elsewhere.
  const cv::Mat& no_data() const { return no_data_; }

 private:
  PinholeCamera out_camera_;
  cv::Mat map_x_, map_y_;  // [H, W] float source coordinates
  cv::Mat no_data_;
};

}  // namespace splatmap
