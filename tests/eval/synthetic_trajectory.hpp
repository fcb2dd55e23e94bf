#pragma once
// Smooth, non-planar camera trajectories generated in code for the evaluation tests.

#include <cmath>

#include "core/trajectory/trajectory.hpp"

namespace splatmap::test {

/// n poses at t_s = t0_s + k * dt_s on a Lissajous-like 3D curve, rotating about a varying axis.
inline Trajectory lissajous_trajectory(size_t n, double dt_s, double t0_s = 1000.0) {
  Trajectory traj;
  for (size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    const Eigen::Vector3d p(std::cos(0.7 * t), 0.5 * std::sin(1.3 * t), 0.2 * t);
    const Eigen::Vector3d phi(0.3 * std::sin(0.5 * t), 0.2 * t, 0.1 * std::cos(t));
    traj.push_back({t0_s + t, SE3(so3_exp(phi), p)});
  }
  return traj;
}

/// Every pose premultiplied by T (a change of world frame).
inline Trajectory left_multiplied(const Trajectory& traj, const SE3& T) {
  Trajectory out = traj;
  for (StampedPose& p : out) p.T_w_c = T * p.T_w_c;
  return out;
}

}  // namespace splatmap::test
