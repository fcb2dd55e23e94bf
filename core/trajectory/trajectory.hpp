#pragma once
// Timestamped camera trajectories and the TUM text format
// ("t_s tx ty tz qx qy qz qw" per line, camera-to-world, '#' comments).
// Parsing and formatting work on strings; reading and writing files is the caller's job (core has
// no I/O).

#include <string>
#include <string_view>
#include <vector>

#include "core/common/status.hpp"
#include "core/geometry/se3.hpp"

namespace splatmap {

struct StampedPose {
  double t_s = 0.0;  ///< seconds
  SE3 T_w_c;         ///< camera-to-world
};

using Trajectory = std::vector<StampedPose>;

/// Parses TUM trajectory text. Blank lines and lines starting with '#' are ignored; any other line
/// must hold 8 finite numbers (commas are accepted as separators). The error names the line.
Result<Trajectory> parse_tum_trajectory(std::string_view text);

/// Formats as TUM text: timestamps with 6 decimals, translations and quaternions with 9 digits.
std::string format_tum_trajectory(const Trajectory& trajectory);

/// Pose at time t_s by geodesic interpolation between the two nearest samples of a trajectory
/// sorted by time. Fails when t_s lies outside [front, back] by more than max_extrapolation_s, or
/// when the bracketing samples are more than max_gap_s apart.
Result<SE3> interpolate_pose(const Trajectory& sorted, double t_s, double max_gap_s,
                             double max_extrapolation_s = 0.0);

}  // namespace splatmap
