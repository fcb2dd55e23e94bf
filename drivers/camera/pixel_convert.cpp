#include "drivers/camera/pixel_convert.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <utility>

namespace splatmap::camera {
namespace {

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

/// Checks the buffer holds `height` rows of `width * bytes_per_px` bytes `stride` apart (0 =
/// packed); returns the effective stride.
Result<int> check_layout(const char* what, std::span<const uint8_t> bytes, int width, int height,
                         int bytes_per_px, int stride) {
  if (width <= 0 || height <= 0) {
    return Error{ErrorCode::kInvalidArgument,
                 std::string(what) + " frame size must be > 0, got " + size_text(width, height)};
  }
  const int row_bytes = width * bytes_per_px;
  const int step = stride == 0 ? row_bytes : stride;
  if (step < row_bytes) {
    return Error{ErrorCode::kInvalidArgument, std::string(what) + " stride " +
                                                  std::to_string(stride) + " < row size " +
                                                  std::to_string(row_bytes)};
  }
  const size_t need = static_cast<size_t>(step) * (height - 1) + row_bytes;
  if (bytes.size() < need) {
    return Error{ErrorCode::kWrongSize, std::string(what) + " frame " + size_text(width, height) +
                                            ": " + std::to_string(bytes.size()) + " bytes, need " +
                                            std::to_string(need)};
  }
  return step;
}

/// A read-only view of the buffer as an image (OpenCV takes a non-const pointer; never written).
cv::Mat view(std::span<const uint8_t> bytes, int width, int height, int type, int step) {
  return cv::Mat(height, width, type, const_cast<uint8_t*>(bytes.data()),  // NOLINT
                 static_cast<size_t>(step));
}

/// (width, height) that a JPEG declares in its frame header (SOFn), read without decoding;
/// nullopt when the markers before it are malformed or the scan starts first.
std::optional<std::pair<int, int>> jpeg_declared_size(std::span<const uint8_t> b) {
  if (b.size() < 4 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;  // SOI
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return std::nullopt;
    const uint8_t marker = b[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // no length field
      i += 2;
      continue;
    }
    if (marker == 0xDA || marker == 0xD9) return std::nullopt;  // scan or end, no frame header
    const size_t length = (size_t{b[i + 2]} << 8) | b[i + 3];
    const bool frame_header =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame_header) {  // length, precision, height, width
      if (length < 7 || i + 9 > b.size()) return std::nullopt;
      return std::pair{(b[i + 7] << 8) | b[i + 8], (b[i + 5] << 8) | b[i + 6]};
    }
    if (length < 2) return std::nullopt;
    i += 2 + length;
  }
  return std::nullopt;
}

Status decode_mjpeg(std::span<const uint8_t> bytes, int width, int height, cv::Mat& rgb) {
  if (bytes.empty()) return Error{ErrorCode::kCorruptImage, "mjpg frame: empty buffer"};
  // The declared size first: a corrupt header can declare up to 65535 x 65535, which OpenCV
  // would allocate and decode for seconds (found by fuzz_pixels: 9480 x 34054 in 423 bytes took
  // 4 s and 1 GB) on the capture thread.
  const std::optional<std::pair<int, int>> declared = jpeg_declared_size(bytes);
  if (!declared) return Error{ErrorCode::kCorruptImage, "mjpg frame: no JPEG frame header"};
  if (declared->first != width || declared->second != height) {
    return Error{ErrorCode::kCorruptImage, "mjpg frame declares " +
                                               size_text(declared->first, declared->second) +
                                               ", expected " + size_text(width, height)};
  }
  const cv::Mat encoded =
      view(bytes, static_cast<int>(bytes.size()), 1, CV_8UC1, static_cast<int>(bytes.size()));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(encoded, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return Error{ErrorCode::kCorruptImage, std::string("mjpg frame: ") + e.what()};
  }
  if (bgr.empty()) return Error{ErrorCode::kCorruptImage, "mjpg frame: not a JPEG image"};
  if (bgr.cols != width || bgr.rows != height) {
    return Error{ErrorCode::kCorruptImage, "mjpg frame decodes to " +
                                               size_text(bgr.cols, bgr.rows) + ", expected " +
                                               size_text(width, height)};
  }
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return std::nullopt;
}

}  // namespace

const char* color_format_name(ColorFormat format) {
  switch (format) {
    case ColorFormat::kYuyv:
      return "yuyv";
    case ColorFormat::kMjpeg:
      return "mjpg";
    case ColorFormat::kRgb24:
      return "rgb24";
    case ColorFormat::kBgr24:
      return "bgr24";
  }
  return "unknown";
}

Status decode_color(ColorFormat format, std::span<const uint8_t> bytes, int width, int height,
                    int stride, cv::Mat& rgb) {
  if (format == ColorFormat::kMjpeg) return decode_mjpeg(bytes, width, height, rgb);
  const char* name = color_format_name(format);
  if (format == ColorFormat::kYuyv && width % 2 != 0) {
    return Error{ErrorCode::kInvalidArgument,
                 "yuyv frame width must be even, got " + std::to_string(width)};
  }
  const int bytes_per_px = format == ColorFormat::kYuyv ? 2 : 3;
  Result<int> step = check_layout(name, bytes, width, height, bytes_per_px, stride);
  if (!step) return step.error();
  switch (format) {
    case ColorFormat::kYuyv:
      // OpenCV's YUV 4:2:2 conversion is BT.601 limited range (Y 16..235), as UVC delivers.
      cv::cvtColor(view(bytes, width, height, CV_8UC2, *step), rgb, cv::COLOR_YUV2RGB_YUYV);
      break;
    case ColorFormat::kRgb24:
      view(bytes, width, height, CV_8UC3, *step).copyTo(rgb);
      break;
    case ColorFormat::kBgr24:
      cv::cvtColor(view(bytes, width, height, CV_8UC3, *step), rgb, cv::COLOR_BGR2RGB);
      break;
    case ColorFormat::kMjpeg:
      break;
  }
  return std::nullopt;
}

Status decode_z16(std::span<const uint8_t> bytes, int width, int height, int stride, double unit_m,
                  cv::Mat& depth_m) {
  if (!(unit_m > 0.0)) {
    return Error{ErrorCode::kInvalidArgument,
                 "z16 depth unit must be > 0, got " + std::to_string(unit_m)};
  }
  Result<int> step = check_layout("z16", bytes, width, height, 2, stride);
  if (!step) return step.error();
  depth_m.create(height, width, CV_32FC1);
  for (int v = 0; v < height; ++v) {
    const uint8_t* row = bytes.data() + static_cast<size_t>(*step) * v;
    auto* out = depth_m.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      const auto z = static_cast<uint16_t>(row[2 * u] | (row[2 * u + 1] << 8));  // little-endian
      out[u] = static_cast<float>(z * unit_m);
    }
  }
  return std::nullopt;
}

}  // namespace splatmap::camera
