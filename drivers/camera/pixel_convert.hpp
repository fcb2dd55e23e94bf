#pragma once
// Camera pixel formats to the pipeline's images (RgbdFrame: rgb CV_8UC3 R,G,B; depth_m CV_32FC1
// metres, 0 = invalid). Pure functions over byte buffers, so every driver (V4L2, libcamera,
// OpenNI2) shares them and tests feed them known images.

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>

#include "core/common/status.hpp"

namespace splatmap::camera {

/// Colour formats a driver can deliver.
enum class ColorFormat : uint8_t {
  kYuyv,   ///< YUYV 4:2:2 (V4L2_PIX_FMT_YUYV), BT.601 limited range
  kMjpeg,  ///< Motion-JPEG (V4L2_PIX_FMT_MJPEG), one JPEG per frame
  kRgb24,  ///< packed R, G, B
  kBgr24,  ///< packed B, G, R
};

/// Short stable name ("yuyv", "mjpg", "rgb24", "bgr24").
const char* color_format_name(ColorFormat format);

/// Decodes one colour frame of `width` x `height` into `rgb` (reused when the size matches).
/// `stride` is bytes per row (0 = packed). Errors: kWrongSize (too few bytes: a short read),
/// kCorruptImage (a JPEG that does not decode or decodes to another size).
Status decode_color(ColorFormat format, std::span<const uint8_t> bytes, int width, int height,
                    int stride, cv::Mat& rgb);

/// Z16 depth (16-bit little-endian units, 0 = no depth) to metres: depth_m = z * unit_m.
/// Errors: kWrongSize on a short buffer.
Status decode_z16(std::span<const uint8_t> bytes, int width, int height, int stride,
                  double unit_m, cv::Mat& depth_m);

}  // namespace splatmap::camera
