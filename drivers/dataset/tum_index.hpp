#pragma once
// The frame lists of a TUM-layout folder: associations.txt ("t_rgb rgb_path t_depth depth_path")
// or rgb.txt and depth.txt ("timestamp path"), paired by nearest timestamp. '#' lines are comments.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/status.hpp"

namespace splatmap {

struct StampedPath {
  double t_s = 0.0;  ///< seconds
  std::string path;  ///< relative to the dataset folder
};

/// One colour frame and its depth partner (none when no depth lies within the tolerance).
struct TumEntry {
  StampedPath rgb;
  std::optional<StampedPath> depth;
};

/// Parses rgb.txt / depth.txt text; the error names the line.
Result<std::vector<StampedPath>> parse_tum_list(std::string_view text);

/// Parses associations.txt text (extra columns after the fourth are ignored).
Result<std::vector<TumEntry>> parse_tum_associations(std::string_view text);

/// Pairs each colour frame (in file order) with the depth frame nearest in time, if that is
/// within max_dt_s; a depth frame may serve several colour frames.
std::vector<TumEntry> associate_tum(const std::vector<StampedPath>& rgb,
                                    std::vector<StampedPath> depth, double max_dt_s);

}  // namespace splatmap
