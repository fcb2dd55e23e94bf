#include "drivers/dataset/image_decode.hpp"

#include <algorithm>
#include <array>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "drivers/file_read.hpp"

namespace splatmap {
namespace {

// PNG file signature (PNG spec 5.2).
constexpr std::array<uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
// The last chunk of every PNG: zero length, type "IEND", CRC (PNG spec 11.2.5).
constexpr std::array<uint8_t, 12> kPngIendChunk = {0,   0,   0,    0,    'I',  'E',
                                                   'N', 'D', 0xAE, 0x42, 0x60, 0x82};
// JPEG start-of-image (followed by a marker byte 0xFF) and end-of-image markers.
constexpr std::array<uint8_t, 3> kJpegStart = {0xFF, 0xD8, 0xFF};
constexpr std::array<uint8_t, 2> kJpegEnd = {0xFF, 0xD9};

template <size_t N>
bool starts_with(const std::vector<uint8_t>& bytes, const std::array<uint8_t, N>& prefix) {
  return bytes.size() >= N && std::equal(prefix.begin(), prefix.end(), bytes.begin());
}

// True if bytes[0, end) ends with `suffix`.
template <size_t N>
bool ends_with(const std::vector<uint8_t>& bytes, size_t end,
               const std::array<uint8_t, N>& suffix) {
  return end >= N && std::equal(suffix.begin(), suffix.end(), bytes.begin() + (end - N));
}

Error corrupt(const std::filesystem::path& path, const std::string& why) {
  return Error{ErrorCode::kCorruptImage, path.string() + ": " + why};
}

}  // namespace

Status check_image_complete(const std::vector<uint8_t>& bytes, const std::filesystem::path& path) {
  size_t end = bytes.size();
  while (end > 0 && bytes[end - 1] == 0) --end;  // zero padding after the last marker
  if (starts_with(bytes, kPngSignature)) {
    if (!ends_with(bytes, end, kPngIendChunk)) {
      return corrupt(path, "truncated PNG (no IEND chunk)");
    }
    return std::nullopt;
  }
  if (starts_with(bytes, kJpegStart)) {
    if (!ends_with(bytes, end, kJpegEnd)) return corrupt(path, "truncated JPEG (no EOI marker)");
    return std::nullopt;
  }
  return corrupt(path, "not a PNG/JPEG image");
}

Status ImageLoader::decode(const std::filesystem::path& path, int flags) {
  if (Status s = read_file_bytes(path, bytes_)) return s;
  if (Status s = check_image_complete(bytes_, path)) return s;
  const cv::Mat buffer(1, static_cast<int>(bytes_.size()), CV_8UC1, bytes_.data());
  cv::imdecode(buffer, flags, &decoded_);
  if (decoded_.empty()) return corrupt(path, "image does not decode");
  return std::nullopt;
}

Status ImageLoader::check_size(const std::filesystem::path& path, cv::Size size) const {
  if (decoded_.size() == size) return std::nullopt;
  return Error{ErrorCode::kWrongSize,
               path.string() + ": image is " + std::to_string(decoded_.cols) + "x" +
                   std::to_string(decoded_.rows) + ", camera is " + std::to_string(size.width) +
                   "x" + std::to_string(size.height)};
}

Status ImageLoader::load_color(const std::filesystem::path& path, cv::Size size, cv::Mat& rgb) {
  if (Status s = decode(path, cv::IMREAD_COLOR)) return s;
  if (Status s = check_size(path, size)) return s;
  cv::cvtColor(decoded_, rgb, cv::COLOR_BGR2RGB);
  return std::nullopt;
}

Status ImageLoader::load_depth(const std::filesystem::path& path, cv::Size size, double units_per_m,
                               cv::Mat& depth_m) {
  if (Status s = decode(path, cv::IMREAD_UNCHANGED)) return s;
  if (decoded_.type() != CV_16UC1) {
    return Error{ErrorCode::kBadDepthFormat, path.string() +
                                                 ": depth must be 16-bit single channel, got " +
                                                 std::to_string(decoded_.elemSize1() * 8) +
                                                 "-bit x" + std::to_string(decoded_.channels())};
  }
  if (Status s = check_size(path, size)) return s;
  decoded_.convertTo(depth_m, CV_32FC1, 1.0 / units_per_m);
  return std::nullopt;
}

Status ImageLoader::load_mask(const std::filesystem::path& path, cv::Size size, cv::Mat& mask) {
  if (Status s = decode(path, cv::IMREAD_GRAYSCALE)) return s;
  if (Status s = check_size(path, size)) return s;
  decoded_.copyTo(mask);
  return std::nullopt;
}

}  // namespace splatmap
