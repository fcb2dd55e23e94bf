#include "drivers/camera/depth_registration.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "core/common/check.hpp"

namespace splatmap::camera {
namespace {

constexpr double kMaxRelativeStep = 0.05;  // neighbours on one surface differ by < 5 % in 1/z
constexpr double kMinDeterminant = 1e-6;   // neighbour offsets (colour px^2) spanning a plane

/// [H_d, W_d] CV_64FC3 (u_c, v_c, 1/z_c) of each depth pixel in the colour camera; 1/z_c = 0
/// where the depth is invalid or the point is behind the colour camera.
/// `warped` is reused when its size matches (the per-frame scratch of the caller's thread).
void warp_points(const cv::Mat& depth_m, const PinholeCamera& depth_camera,
                 const PinholeCamera& color_camera, const SE3& T_c_d, cv::Mat& warped) {
  warped.create(depth_m.size(), CV_64FC3);
  warped.setTo(cv::Scalar::all(0.0));
  const Eigen::Matrix3d R_c_d = T_c_d.rotation_matrix();
  const Eigen::Vector3d& t_c_d = T_c_d.translation();
  for (int v = 0; v < depth_m.rows; ++v) {
    const auto* z_row = depth_m.ptr<float>(v);
    auto* out = warped.ptr<cv::Vec3d>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z_d = z_row[u];
      if (!(z_d > 0.0f) || !std::isfinite(z_d)) continue;
      const Eigen::Vector3d p_c = R_c_d * depth_camera.backproject(u, v, z_d) + t_c_d;
      if (!(p_c.z() > 0.0)) continue;
      const Eigen::Vector2d px = color_camera.project(p_c);
      out[u] = cv::Vec3d(px.x(), px.y(), 1.0 / p_c.z());
    }
  }
}

/// Offset (du, dv, dw) from depth pixel (u, v) to a neighbour along `axis` (0: u, 1: v) on the
/// same surface: the forward one, else the backward one; false at a depth edge.
bool neighbour_step(const cv::Mat& warped, int u, int v, int axis, Eigen::Vector3d& step) {
  const cv::Vec3d& p = warped.at<cv::Vec3d>(v, u);
  for (int dir : {1, -1}) {
    const int un = u + (axis == 0 ? dir : 0);
    const int vn = v + (axis == 1 ? dir : 0);
    if (un < 0 || vn < 0 || un >= warped.cols || vn >= warped.rows) continue;
    const cv::Vec3d& q = warped.at<cv::Vec3d>(vn, un);
    if (q[2] == 0.0 || std::abs(q[2] - p[2]) > kMaxRelativeStep * p[2]) continue;
    step = Eigen::Vector3d(q[0] - p[0], q[1] - p[1], q[2] - p[2]);
    return true;
  }
  return false;
}

/// Gradient of 1/z_c over colour pixels at depth pixel (u, v) from its neighbours' warps (exact
/// on a plane, where 1/z is affine in the image); false at edges or when degenerate.
bool inverse_depth_gradient(const cv::Mat& warped, int u, int v, Eigen::Vector2d& gradient) {
  Eigen::Vector3d a, b;
  if (!neighbour_step(warped, u, v, 0, a) || !neighbour_step(warped, u, v, 1, b)) return false;
  Eigen::Matrix2d A;
  A << a.x(), a.y(), b.x(), b.y();
  if (std::abs(A.determinant()) < kMinDeterminant) return false;
  gradient = A.inverse() * Eigen::Vector2d(a.z(), b.z());
  return true;
}

}  // namespace

void register_depth_to_color(const cv::Mat& depth_m, const PinholeCamera& depth_camera,
                             const PinholeCamera& color_camera, const SE3& T_c_d,
                             cv::Mat& out_depth_m) {
  SPLATMAP_CHECK(depth_m.type() == CV_32FC1, "register_depth_to_color: depth must be CV_32FC1");
  SPLATMAP_CHECK(depth_m.cols == depth_camera.width && depth_m.rows == depth_camera.height,
                 "register_depth_to_color: depth size differs from the depth camera's");
  // A camera source registers every frame on its capture thread: no allocation per frame.
  thread_local cv::Mat warped;
  warp_points(depth_m, depth_camera, color_camera, T_c_d, warped);
  out_depth_m.create(color_camera.height, color_camera.width, CV_32FC1);
  out_depth_m.setTo(0.0f);
  for (int v = 0; v < warped.rows; ++v) {
    for (int u = 0; u < warped.cols; ++u) {
      const cv::Vec3d& p = warped.at<cv::Vec3d>(v, u);
      if (p[2] == 0.0) continue;
      const double u_c = std::round(p[0]);
      const double v_c = std::round(p[1]);
      if (!(u_c >= 0.0 && u_c < color_camera.width && v_c >= 0.0 && v_c < color_camera.height)) {
        continue;
      }
      // Move the depth to the pixel centre along the local surface (rounding adds no error).
      double w = p[2];
      Eigen::Vector2d gradient;
      if (inverse_depth_gradient(warped, u, v, gradient)) {
        const double w_centre = w + gradient.dot(Eigen::Vector2d(u_c - p[0], v_c - p[1]));
        if (w_centre > 0.0) w = w_centre;
      }
      float& z_out = out_depth_m.at<float>(static_cast<int>(v_c), static_cast<int>(u_c));
      const auto z_c = static_cast<float>(1.0 / w);
      if (z_out == 0.0f || z_c < z_out) z_out = z_c;  // z-buffer: the nearest surface wins
    }
  }
}

}  // namespace splatmap::camera
