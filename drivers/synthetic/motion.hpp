#pragma once
// Ground-truth motion of the synthetic sequence: a hand-held-like camera loop around the table and
// a person walking back and forth behind it. Both are smooth closed-form functions of time.

#include <Eigen/Core>

#include "core/geometry/se3.hpp"

namespace splatmap::synthetic {

/// Camera-to-world pose T_w_c at t_s (optical frame: x right, y down, z forward). The camera
/// circles the room's centre on an ellipse (about 0.3-0.5 m/s, one loop in 20 s) looking across
/// the table at the far side of the room, with small multi-sine position and orientation jitter
/// and a little roll.
SE3 camera_pose_at(double t_s);

/// Displacement of the person from its rest position at t_s: back and forth along world x,
/// up to about 1 m/s, crossing the camera's view around t_s = 5 s.
Eigen::Vector3d person_offset_at(double t_s);

/// The walk-up path instead: from `rest_w` (the person's rest centre) the person walks up to
/// the point 0.55 m in front of the camera's position at t_s = 4 s (t_s 1-4 s), stands there
/// (4-7 s) while the camera moves on, and walks back (7-9 s). Displacement from rest_w; the
/// person stays upright (z unchanged).
Eigen::Vector3d person_approach_offset_at(double t_s, const Eigen::Vector3d& rest_w);

}  // namespace splatmap::synthetic
