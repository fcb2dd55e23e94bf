#include "drivers/synthetic/synthetic_config.hpp"

#include <cmath>
#include <string>

namespace splatmap {
namespace {

Error bad(const std::string& field, const std::string& bound, double got) {
  constexpr double kMaxExactInt = 1e15;  // print integral values without decimals below this
  std::string value = std::to_string(got);
  if (std::abs(got) < kMaxExactInt && got == std::floor(got)) {
    value = std::to_string(static_cast<int64_t>(got));
  }
  return Error{ErrorCode::kInvalidArgument,
               "synthetic." + field + " must be " + bound + ", got " + value};
}

bool positive(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

Status SyntheticConfig::validate() const {
  if (Status s = camera.validate()) {
    return Error{ErrorCode::kInvalidArgument, "synthetic." + s->detail};
  }
  if (camera.has_distortion()) {
    return Error{ErrorCode::kInvalidArgument,
                 "synthetic.camera.distortion must be all zero (frames are rendered undistorted)"};
  }
  if (num_frames < 1) return bad("num_frames", ">= 1", num_frames);
  if (first_frame < 0 || first_frame >= num_frames) {
    return bad("first_frame", ">= 0 and < num_frames", first_frame);
  }
  if (!positive(rate_hz)) return bad("rate_hz", "finite and > 0", rate_hz);
  if (num_threads < 1) return bad("num_threads", ">= 1", num_threads);
  if (!positive(disparity_baseline_m)) {
    return bad("disparity_baseline_m", "finite and > 0", disparity_baseline_m);
  }
  if (!positive(disparity_step_px)) {
    return bad("disparity_step_px", "finite and > 0", disparity_step_px);
  }
  if (!positive(max_range_m)) return bad("max_range_m", "finite and > 0", max_range_m);
  if (!positive(edge_jump_rel)) return bad("edge_jump_rel", "finite and > 0", edge_jump_rel);
  if (!(grazing_cos_min >= 0.0 && grazing_cos_min < 1.0)) {
    return bad("grazing_cos_min", "in [0, 1)", grazing_cos_min);
  }
  if (dropout_blobs < 0) return bad("dropout_blobs", ">= 0", dropout_blobs);
  if (!(std::isfinite(dropout_radius_px) && dropout_radius_px >= 1.0)) {
    return bad("dropout_radius_px", "finite and >= 1", dropout_radius_px);
  }
  if (!(std::isfinite(color_noise_sigma) && color_noise_sigma >= 0.0)) {
    return bad("color_noise_sigma", "finite and >= 0", color_noise_sigma);
  }
  return std::nullopt;
}

}  // namespace splatmap
