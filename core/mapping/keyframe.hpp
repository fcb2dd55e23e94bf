#pragma once
// A keyframe: a processed frame (owned, deep-copied) with the pose tracking gave it.

#include <cstdint>
#include <memory>

#include "core/frame/processed_frame.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap {

struct Keyframe {
  int64_t id = 0;        ///< keyframe number, from 0
  ProcessedFrame frame;  ///< owns its pixels (ProcessedFrame::clone())
  SE3 T_w_c;             ///< pose from tracking
  int segment = 0;       ///< map segment the keyframe belongs to (slam_pipeline.hpp)
  /// The first keyframe of a segment: the mapper starts over from start_map (a map kept from
  /// an earlier segment) or, when it is null, from an empty map.
  bool starts_segment = false;
  std::shared_ptr<const GaussianMap> start_map;
};

}  // namespace splatmap
