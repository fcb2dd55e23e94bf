#pragma once
// A keyframe: a processed frame (owned, deep-copied) with the pose tracking gave it, the opacity
// of the render tracking made for it, and the decoupled masks the mapper derives
// (dynamic_masks.hpp): frame.weight is the semantic prior M'_sem.

#include <cstdint>
#include <memory>

#include "core/frame/processed_frame.hpp"
#include "core/geometry/pose_adam.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/masking/dynamic_masks.hpp"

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
  /// [H, W] CV_32FC1 opacity of tracking's render at the frame's prediction; empty = none
  /// (first keyframe, relocalised frames): M_vis = 1.
  cv::Mat visibility;
  KeyframeMasks masks;  ///< set by the mapper; empty masks = frame.weight for every stage
  PoseAdam pose_adam;   ///< the mapper's pose refinement state (mapper.hpp)

  const cv::Mat& expand_mask() const { return masks.expand.empty() ? frame.weight : masks.expand; }
  const cv::Mat& map_mask() const { return masks.map.empty() ? frame.weight : masks.map; }
  const cv::Mat& back_mask() const { return masks.back.empty() ? frame.weight : masks.back; }
};

}  // namespace splatmap
