#pragma once
// The LCM converter (the one file that includes the lcm-gen types): pipeline values <-> LCM
// messages. The bus transport itself comes with the daemon (issue 5).

#include <cstdint>

#include "core/geometry/se3.hpp"
#include "splatmap_lcm/pose_t.hpp"

namespace splatmap::bus {

/// Pose message (bot_core.pose_t layout) of camera-to-map pose T_w_c at time t_s; velocities
/// and accelerations are zero (not estimated).
splatmap_lcm::pose_t to_lcm_pose(double t_s, const SE3& T_w_c);

/// Camera-to-map pose of a pose message.
SE3 from_lcm_pose(const splatmap_lcm::pose_t& msg);

/// Microseconds of a time in seconds (LCM's `utime` convention), rounded.
int64_t to_utime(double t_s);

}  // namespace splatmap::bus
