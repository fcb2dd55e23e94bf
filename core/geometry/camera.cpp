#include "core/geometry/camera.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

namespace splatmap {

bool PinholeCamera::has_distortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

Status PinholeCamera::validate() const {
  auto bad = [](const std::string& what) { return Error{ErrorCode::kInvalidArgument, what}; };
  if (!(width > 0) || !(height > 0)) {
    return bad("camera.width and camera.height must be > 0, got " + std::to_string(width) + "x" +
               std::to_string(height));
  }
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    return bad("camera.fx and camera.fy must be finite and > 0, got " + std::to_string(fx) + ", " +
               std::to_string(fy));
  }
  if (!std::isfinite(cx) || !std::isfinite(cy))
    return bad("camera.cx and camera.cy must be finite");
  for (double d : distortion) {
    if (!std::isfinite(d)) return bad("camera.distortion coefficients must be finite");
  }
  return std::nullopt;
}

PinholeCamera PinholeCamera::scaled(int level) const {
  SPLATMAP_CHECK(level >= 0, "pyramid level must be >= 0");
  PinholeCamera c = *this;
  c.width = width >> level;
  c.height = height >> level;
  const double sx = static_cast<double>(c.width) / width;
  const double sy = static_cast<double>(c.height) / height;
  c.fx = fx * sx;
  c.fy = fy * sy;
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

Undistorter::Undistorter(const PinholeCamera& camera) : out_camera_(camera) {
  out_camera_.distortion = {};
  // For each output (undistorted) pixel, the source pixel under the Brown-Conrady model.
  const auto [k1, k2, p1, p2, k3] = camera.distortion;
  map_x_.create(camera.height, camera.width, CV_32FC1);
  map_y_.create(camera.height, camera.width, CV_32FC1);
  for (int v = 0; v < camera.height; ++v) {
    auto* mx = map_x_.ptr<float>(v);
    auto* my = map_y_.ptr<float>(v);
    for (int u = 0; u < camera.width; ++u) {
      const double x = (u - camera.cx) / camera.fx;
      const double y = (v - camera.cy) / camera.fy;
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
      const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
      mx[u] = static_cast<float>(camera.fx * xd + camera.cx);
      my[u] = static_cast<float>(camera.fy * yd + camera.cy);
    }
  }
  // Bilinear resampling needs both neighbours inside the image.
  no_data_.create(camera.height, camera.width, CV_8UC1);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const float x = map_x_.at<float>(v, u), y = map_y_.at<float>(v, u);
      const bool inside =
          x >= 0.0f && x <= camera.width - 1.0f && y >= 0.0f && y <= camera.height - 1.0f;
      no_data_.at<uint8_t>(v, u) = inside ? 0 : 255;
    }
  }
}

void Undistorter::undistort_color(const cv::Mat& rgb_in, cv::Mat& rgb_out) const {
  cv::remap(rgb_in, rgb_out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar());
}

void Undistorter::undistort_depth(const cv::Mat& depth_in, cv::Mat& depth_out) const {
  cv::remap(depth_in, depth_out, map_x_, map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
            cv::Scalar(0.0));
}

}  // namespace splatmap
