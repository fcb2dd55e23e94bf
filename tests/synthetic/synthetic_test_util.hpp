#pragma once
// Helpers shared by the synthetic-source tests: slow, obviously correct oracles.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "drivers/synthetic/synthetic_source.hpp"

namespace splatmap::test {

/// Reads up to n frames (deep copies).
inline std::vector<RgbdFrame> read_frames(SyntheticSource& source, int n) {
  std::vector<RgbdFrame> frames;
  RgbdFrame f;
  for (int i = 0; i < n && source.next(f).status == ReadStatus::kFrame; ++i) {
    RgbdFrame copy = f;
    copy.rgb = f.rgb.clone();
    copy.depth_m = f.depth_m.clone();
    copy.mask = f.mask.clone();
    frames.push_back(copy);
  }
  return frames;
}

/// World point of pixel (u, v) of a frame with ground truth.
inline Eigen::Vector3d world_point(const RgbdFrame& f, int u, int v) {
  return *f.T_w_c_gt * f.camera.backproject(u, v, f.depth_m.at<float>(v, u));
}

/// Signed distance-like measure of p_w to the surface of `box`: max over axes of |p_b| - h in the
/// box frame (0 on the surface, < 0 inside, > 0 outside).
inline double box_surface_offset(const synthetic::SceneBox& box, const Eigen::Vector3d& center_w,
                                 const Eigen::Vector3d& p_w) {
  const Eigen::Vector3d p_b = box.rotation().transpose() * (p_w - center_w);
  return (p_b.cwiseAbs() - box.half_m).maxCoeff();
}

/// Grey level (mean of R, G, B) as float.
inline cv::Mat grey(const cv::Mat& rgb) {
  cv::Mat g(rgb.size(), CV_32FC1);
  for (int v = 0; v < rgb.rows; ++v) {
    for (int u = 0; u < rgb.cols; ++u) {
      const cv::Vec3b c = rgb.at<cv::Vec3b>(v, u);
      g.at<float>(v, u) = (c[0] + c[1] + c[2]) / 3.0f;
    }
  }
  return g;
}

/// Bilinear sample of a float image at (x, y) inside [0, W-1] x [0, H-1].
inline float bilinear(const cv::Mat& img, double x, double y) {
  const int x0 = std::min(static_cast<int>(x), img.cols - 2);
  const int y0 = std::min(static_cast<int>(y), img.rows - 2);
  const double ax = x - x0, ay = y - y0;
  const double top = img.at<float>(y0, x0) * (1 - ax) + img.at<float>(y0, x0 + 1) * ax;
  const double bottom = img.at<float>(y0 + 1, x0) * (1 - ax) + img.at<float>(y0 + 1, x0 + 1) * ax;
  return static_cast<float>(top * (1 - ay) + bottom * ay);
}

/// Reference ray caster (double precision, one box at a time): depth along the optical axis of
/// pixel (u, v) seen from T_w_c, the person included when person_center_w is given.
inline double reference_depth(const synthetic::Scene& scene, const PinholeCamera& cam,
                              const SE3& T_w_c, double u, double v,
                              const Eigen::Vector3d* person_center_w = nullptr) {
  const Eigen::Vector3d d_w =
      T_w_c.rotation() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  // Ray parameters where the ray enters and leaves the box (t_in > t_out: missed).
  auto slabs = [&](const synthetic::SceneBox& box, const Eigen::Vector3d& c_w) {
    const Eigen::Matrix3d R_b_w = box.rotation().transpose();
    const Eigen::Vector3d o = R_b_w * (T_w_c.translation() - c_w), d = R_b_w * d_w;
    double t_in = -1e30, t_out = 1e30;
    for (int k = 0; k < 3; ++k) {
      const double t0 = (-box.half_m[k] - o[k]) / d[k], t1 = (box.half_m[k] - o[k]) / d[k];
      t_in = std::max(t_in, std::min(t0, t1));
      t_out = std::min(t_out, std::max(t0, t1));
    }
    return std::pair<double, double>(t_in, t_out);
  };
  double best = slabs(scene.room, scene.room.center_w).second;
  auto consider = [&](const synthetic::SceneBox& box, const Eigen::Vector3d& c_w) {
    const auto [t_in, t_out] = slabs(box, c_w);
    if (t_in > 0.0 && t_in <= t_out && t_in < best) best = t_in;
  };
  for (const auto& box : scene.furniture) consider(box, box.center_w);
  if (person_center_w) consider(scene.person, *person_center_w);
  return best;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace splatmap::test
