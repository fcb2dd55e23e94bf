// libFuzzer harness: the dataset image decoders (PNG/JPEG colour, 16-bit PNG depth, masks) on
// arbitrary file contents, through a file in /dev/shm (the loaders read paths).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "drivers/dataset/image_decode.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path =
      std::filesystem::path("/dev/shm") / ("splatmap_fuzz_image_" + std::to_string(getpid()));
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  static splatmap::ImageLoader loader;
  cv::Mat rgb, depth, mask;
  for (const cv::Size s : {cv::Size(8, 8), cv::Size(64, 48)}) {
    (void)loader.load_color(path, s, rgb);
    (void)loader.load_depth(path, s, 5000.0, depth);
    (void)loader.load_mask(path, s, mask);
  }
  return 0;
}
