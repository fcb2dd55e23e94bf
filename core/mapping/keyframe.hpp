#pragma once
// A keyframe: a processed frame (owned, deep-copied) with the pose tracking gave it.

#include <cstdint>

#include "core/frame/processed_frame.hpp"
#include "core/geometry/se3.hpp"

namespace splatmap {

struct Keyframe {
  int64_t id = 0;        ///< keyframe number, from 0
  ProcessedFrame frame;  ///< owns its pixels (ProcessedFrame::clone())
  SE3 T_w_c;             ///< pose from tracking
};

}  // namespace splatmap
