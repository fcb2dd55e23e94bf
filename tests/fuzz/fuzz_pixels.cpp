// libFuzzer harness: the camera drivers' pixel conversions (YUYV, MJPG, RGB24/BGR24, Z16 with
// stride). The first 6 bytes choose format, width, height and stride; the rest is the frame.
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>

#include "drivers/camera/pixel_convert.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 6) return 0;
  using splatmap::camera::ColorFormat;
  const auto format = static_cast<ColorFormat>(data[0] % 4);
  const int width = 1 + data[1] % 64;
  const int height = 1 + data[2] % 48;
  const int stride = data[3] % 2 == 0 ? 0 : width * 3 + data[4] % 8;
  const std::span<const uint8_t> frame(data + 6, size - 6);
  static cv::Mat rgb, depth;  // reused, as the drivers do
  (void)splatmap::camera::decode_color(format, frame, width, height, stride, rgb);
  const int zstride = data[5] % 2 == 0 ? 0 : width * 2 + data[5] % 7;
  (void)splatmap::camera::decode_z16(frame, width, height, zstride, 0.001, depth);
  return 0;
}
