#include "core/pipeline/keyframe_selector.hpp"

#include <numbers>
#include <string>

namespace splatmap {

Status KeyframeConfig::validate() const {
  auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, m}; };
  if (!(max_translation_m > 0.0)) return bad("keyframes.max_translation_m must be > 0");
  if (!(max_rotation_deg > 0.0)) return bad("keyframes.max_rotation_deg must be > 0");
  if (!(min_overlap >= 0.0 && min_overlap <= 1.0)) {
    return bad("keyframes.min_overlap must be in [0, 1]");
  }
  if (!(urgent_overlap >= 0.0 && urgent_overlap <= min_overlap)) {
    return bad("keyframes.urgent_overlap must be in [0, keyframes.min_overlap]");
  }
  if (max_interval < 1) {
    return bad("keyframes.max_interval must be >= 1, got " + std::to_string(max_interval));
  }
  return std::nullopt;
}

bool KeyframeSelector::select(const SE3& T_w_c, const TrackingQuality& quality) {
  ++frames_since_;
  bool take =
      !has_last_ || frames_since_ >= config_.max_interval || quality.overlap < config_.min_overlap;
  if (!take) {
    const SE3 motion = T_w_last_.inverse() * T_w_c;
    take = motion.translation().norm() > config_.max_translation_m ||
           motion.angle() > config_.max_rotation_deg * std::numbers::pi / 180.0;
  }
  if (take) force(T_w_c);
  return take;
}

void KeyframeSelector::force(const SE3& T_w_c) {
  T_w_last_ = T_w_c;
  frames_since_ = 0;
  has_last_ = true;
}

}  // namespace splatmap
