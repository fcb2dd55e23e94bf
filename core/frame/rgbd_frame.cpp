#include "core/frame/rgbd_frame.hpp"

#include <string>

namespace splatmap {

Status validate_frame(const RgbdFrame& f) {
  auto size_str = [](const cv::Mat& m) {
    return std::to_string(m.cols) + "x" + std::to_string(m.rows);
  };
  if (f.rgb.empty() || f.rgb.type() != CV_8UC3) {
    return Error{ErrorCode::kCorruptImage, "rgb must be a non-empty 8-bit 3-channel image"};
  }
  if (f.depth_m.empty() || f.depth_m.type() != CV_32FC1) {
    return Error{ErrorCode::kBadDepthFormat, "depth must be a non-empty float image in metres"};
  }
  if (f.depth_m.size() != f.rgb.size()) {
    return Error{ErrorCode::kWrongSize,
                 "depth " + size_str(f.depth_m) + " differs from rgb " + size_str(f.rgb)};
  }
  if (f.rgb.cols != f.camera.width || f.rgb.rows != f.camera.height) {
    return Error{ErrorCode::kWrongSize, "image " + size_str(f.rgb) + " differs from camera " +
                                            std::to_string(f.camera.width) + "x" +
                                            std::to_string(f.camera.height)};
  }
  if (!f.mask.empty() && (f.mask.type() != CV_8UC1 || f.mask.size() != f.rgb.size())) {
    return Error{ErrorCode::kWrongSize, "mask must be 8-bit single channel of the image's size"};
  }
  if (!f.no_data.empty() && (f.no_data.type() != CV_8UC1 || f.no_data.size() != f.rgb.size())) {
    return Error{ErrorCode::kWrongSize,
                 "no-data mask must be 8-bit single channel of the image's size"};
  }
  return std::nullopt;
}

}  // namespace splatmap
