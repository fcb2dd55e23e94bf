#pragma once
// Residuals of the coarse tracker (internal to core/tracking): projective association of the
// current frame's points into the model maps of one pyramid level, the point-to-plane and
// photometric residuals with their Jacobians (coarse_tracker.hpp), Huber-weighted normal
// equations accumulated in double, and the quality statistics of a pose.

#include <Eigen/Core>
#include <span>

#include "core/geometry/camera.hpp"
#include "core/geometry/se3.hpp"
#include "core/tracking/coarse_pyramid.hpp"

namespace splatmap::coarse {

/// One pyramid level as the residuals see it.
struct LevelView {
  const FramePoints* points = nullptr;  // current-frame points
  std::span<const GeoTexel> geo;        // [H * W] model vertices and normals
  std::span<const PhotoTexel> photo;    // [H * W] model intensity and gradient
  PinholeCamera model_camera;           // camera of the model maps at this level
};

/// Residual scales and thresholds (from CoarseTrackerConfig).
struct ResidualParams {
  float inv_geo_sigma = 100.0f;   // 1 / geo_sigma_m
  float inv_photo_sigma = 20.0f;  // 1 / photo_sigma
  float photo_weight = 1.0f;      // relative weight of the photometric term
  float huber_k = 2.0f;           // Huber threshold on the scaled residual
  float max_dist2_m2 = 0.0064f;   // max_point_distance_m^2
  float min_gradient2 = 0.0f;     // min_gradient^2
};

/// Gauss-Newton system of one linearisation: H delta = -b for T_m_c <- exp(delta) T_m_c.
struct NormalEquations {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Vector6d b = Vector6d::Zero();
  double cost = 0.0;      // sum of weighted squared scaled residuals
  int num_residuals = 0;  // geometric + photometric residuals used
};

/// Inlier statistics at a pose (see CoarseResult): an inlier is a point associated with a model
/// vertex within the distance threshold; a covered point lands on a model pixel with depth.
struct Quality {
  int num_points = 0;   // current-frame points (valid depth, weight > 0)
  int num_covered = 0;  // of those, points that project onto the map's rendered surface
  int num_inliers = 0;
  double sum_geo2_m2 = 0.0;  // sum of squared point-to-plane residuals of inliers with a normal
  int num_geo = 0;
  double sum_photo2 = 0.0;  // sum of squared photometric residuals of inliers (where sampled)
  int num_photo = 0;
};

/// Accumulates the normal equations of all points of `level` at pose T_m_c; fills `quality`
/// (if not null) with the statistics at that pose on the way.
void linearize(const LevelView& level, const SE3& T_m_c, const ResidualParams& params,
               NormalEquations& out, Quality* quality = nullptr);

/// The statistics alone (no Jacobians).
Quality evaluate_quality(const LevelView& level, const SE3& T_m_c, const ResidualParams& params);

}  // namespace splatmap::coarse
