#pragma once
// Image loading shared by the dataset sources. Files are read into memory and decoded with
// cv::imdecode, so that a missing file (kMissingFile), an unreadable one (kUnreadable), a truncated
// or corrupt one (kCorruptImage), a wrong size (kWrongSize) and 8-bit depth (kBadDepthFormat) each
// give their own error. Errors name the file. Nothing is printed.

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "core/common/status.hpp"

namespace splatmap {

/// kCorruptImage unless `bytes` is a complete PNG (ends with the IEND chunk) or JPEG (ends with
/// the EOI marker); trailing zero padding is allowed. libjpeg decodes a truncated JPEG with only a
/// warning, so this check comes before decoding.
Status check_image_complete(const std::vector<uint8_t>& bytes, const std::filesystem::path& path);

/// Loads images of a known size, keeping its byte and decode buffers between calls.
class ImageLoader {
 public:
  /// PNG or JPEG colour into rgb: [H, W] CV_8UC3 in R, G, B order.
  Status load_color(const std::filesystem::path& path, cv::Size size, cv::Mat& rgb);
  /// 16-bit single-channel PNG into depth_m: [H, W] CV_32FC1 metres = raw / units_per_m
  /// (0 stays 0, invalid).
  Status load_depth(const std::filesystem::path& path, cv::Size size, double units_per_m,
                    cv::Mat& depth_m);
  /// Mask image into mask: [H, W] CV_8UC1 (colour masks are converted to grey).
  Status load_mask(const std::filesystem::path& path, cv::Size size, cv::Mat& mask);

 private:
  /// Reads, checks and decodes `path` with imread `flags` into decoded_.
  Status decode(const std::filesystem::path& path, int flags);
  Status check_size(const std::filesystem::path& path, cv::Size size) const;

  std::vector<uint8_t> bytes_;
  cv::Mat decoded_;
};

}  // namespace splatmap
