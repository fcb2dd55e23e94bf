// MaskingConfig::validate(): every field with its bound, prefix "masking.".
#include "core/masking/masking_config.hpp"

#include <cmath>
#include <string>
#include <string_view>

namespace splatmap {

namespace {
constexpr std::string_view kOnnxPrefix = "onnx:";
}  // namespace

SemanticSource MaskingConfig::semantic_source() const {
  if (semantic == "recording") return SemanticSource::kRecording;
  if (semantic == "hog") return SemanticSource::kHog;
  if (semantic == "bus") return SemanticSource::kBus;
  if (semantic.starts_with(kOnnxPrefix)) return SemanticSource::kOnnx;
  return SemanticSource::kNone;
}

std::string MaskingConfig::onnx_model() const {
  return semantic.starts_with(kOnnxPrefix) ? semantic.substr(kOnnxPrefix.size()) : std::string();
}

Status MaskingConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& bound, double value) {
    return Error{ErrorCode::kInvalidArgument,
                 "masking." + field + " must be " + bound + ", got " + std::to_string(value)};
  };
  if (semantic_source() == SemanticSource::kNone && semantic != "none") {
    return Error{
        ErrorCode::kInvalidArgument,
        "masking.semantic must be none, recording, bus, onnx:PATH or hog, got '" + semantic + "'"};
  }
  if (semantic_source() == SemanticSource::kOnnx && onnx_model().empty()) {
    return Error{ErrorCode::kInvalidArgument, "masking.semantic onnx needs a model: onnx:PATH"};
  }
  if (!(onnx_threshold > 0.0 && onnx_threshold < 1.0)) {
    return bad("onnx_threshold", "in (0, 1)", onnx_threshold);
  }
  if (dilation_px < 0) return bad("dilation_px", ">= 0", dilation_px);
  if (!(tau_map >= 0.0 && tau_map < 1.0)) return bad("tau_map", "in [0, 1)", tau_map);
  if (!(tau_geo_m > 0.0 && std::isfinite(tau_geo_m))) {
    return bad("tau_geo_m", "finite and > 0", tau_geo_m);
  }
  if (!(tau_break > 0.0 && tau_break <= 1.0)) return bad("tau_break", "in (0, 1]", tau_break);
  if (backtrack_keyframes < 0) return bad("backtrack_keyframes", ">= 0", backtrack_keyframes);
  if (!(backtrack_weight >= 0.0 && std::isfinite(backtrack_weight))) {
    return bad("backtrack_weight", "finite and >= 0", backtrack_weight);
  }
  if (history_size < 0) return bad("history_size", ">= 0", history_size);
  if (backtrack_pixel_stride < 1) {
    return bad("backtrack_pixel_stride", ">= 1", backtrack_pixel_stride);
  }
  return std::nullopt;
}

}  // namespace splatmap
