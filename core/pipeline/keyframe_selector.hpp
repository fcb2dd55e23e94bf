#pragma once
// Keyframe selection: a tracked frame becomes a keyframe when the camera has moved or turned
// enough since the last keyframe, when the map covers too little of it (the coarse tracker's
// overlap, associated / valid-depth pixels, is the measure), or when max_interval frames have
// passed (GS-SLAM uses mu_k = 5 on TUM RGB-D).

#include <cstdint>

#include "core/common/status.hpp"
#include "core/geometry/se3.hpp"
#include "core/tracking/tracker.hpp"

namespace splatmap {

struct KeyframeConfig {
  double max_translation_m = 0.08;  ///< new keyframe after this much motion, metres
  double max_rotation_deg = 8.0;    ///< ... or this much rotation, degrees
  double min_overlap = 0.85;        ///< ... or when the overlap drops below this, [0, 1]
  int max_interval = 5;             ///< ... or after this many frames (>= 1)
  double urgent_overlap = 0.5;      ///< below this overlap a keyframe interrupts mapping
                                    ///< of the previous one, [0, min_overlap]

  /// Checks the fields; the error names the field (prefix "keyframes.") and its bound.
  Status validate() const;
};

class KeyframeSelector {
 public:
  explicit KeyframeSelector(const KeyframeConfig& config) : config_(config) {}

  /// Decides for a frame tracked at T_w_c (state kTracking or kRecovered) and records it when
  /// selected. The first call always selects.
  bool select(const SE3& T_w_c, const TrackingQuality& quality);
  /// Records a keyframe chosen for another reason (e.g. the initialising frame).
  void force(const SE3& T_w_c);

 private:
  KeyframeConfig config_;
  SE3 T_w_last_;
  int frames_since_ = 0;
  bool has_last_ = false;
};

}  // namespace splatmap
