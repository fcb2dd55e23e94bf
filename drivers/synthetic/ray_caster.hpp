#pragma once
// Renders the synthetic scene by casting one ray per pixel centre against the room and its boxes
// (analytic slab tests in each box's frame). Colour comes from the hit face's texture; depth is z
// along the optical axis. Per-frame work: a few float 3x3 setups per box, then one pass over the
// image split over threads; nothing is allocated beyond the output images.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "drivers/synthetic/scene.hpp"

namespace splatmap::synthetic {

/// Optional per-pixel outputs besides colour and depth.
struct RenderExtras {
  cv::Mat* mask = nullptr;           ///< [H, W] CV_8UC1: 255 where the person is the first hit
  cv::Mat* cos_incidence = nullptr;  ///< [H, W] CV_32FC1: |cos| of the ray-normal angle
};

class RayCaster {
 public:
  /// camera: pinhole without distortion; num_threads >= 1 threads per frame.
  RayCaster(const PinholeCamera& camera, int num_threads);

  /// Renders `scene` from T_w_c into rgb ([H, W] CV_8UC3, R G B) and depth_m ([H, W] CV_32FC1).
  /// With person_offset_w the person is drawn at its rest position plus that offset; without it
  /// the person is absent. Every pixel hits a surface (the camera must be inside the room).
  void render(const Scene& scene, const SE3& T_w_c,
              const std::optional<Eigen::Vector3d>& person_offset_w, cv::Mat& rgb, cv::Mat& depth_m,
              const RenderExtras& extras = {}) const;

  const PinholeCamera& camera() const { return camera_; }

 private:
  PinholeCamera camera_;
  int num_threads_;
  std::vector<float> x_over_z_;  // [W] (u - cx) / fx
  std::vector<float> y_over_z_;  // [H] (v - cy) / fy
};

}  // namespace splatmap::synthetic
