// libFuzzer harness: LCM messages the daemon or a replay decodes (rgbd_frame_t, status_t), and
// the LCM log reader (a whole log file of arbitrary bytes through a file in /dev/shm).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "service/bus/lcm_convert.hpp"
#include "service/bus/lcmlog_source.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0];
  ++data;
  --size;
  if (mode % 3 == 0) {
    splatmap_lcm::rgbd_frame_t msg;  // as LcmLogSource decodes each event
    if (!splatmap::bus::decode_lcm_frame(data, static_cast<int>(size), msg)) {
      splatmap::RgbdFrame frame;
      (void)splatmap::bus::from_lcm_frame(msg, frame);
    }
  } else if (mode % 3 == 1) {
    // status_t is decoded by clients, not the daemon, through decode_lcm_status (lcm-gen's
    // decoder reads past the buffer for a string length of INT32_MIN).
    splatmap_lcm::status_t msg;
    if (!splatmap::bus::decode_lcm_status(data, static_cast<int>(size), msg)) {
      (void)splatmap::bus::from_lcm_status(msg);
    }
  } else {
    static const std::filesystem::path path =
        std::filesystem::path("/dev/shm") / ("splatmap_fuzz_lcmlog_" + std::to_string(getpid()));
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    }
    auto source = splatmap::bus::LcmLogSource::open(path);
    if (source) {
      splatmap::RgbdFrame frame;
      for (int i = 0; i < 64; ++i) {
        if ((*source)->next(frame).status == splatmap::ReadStatus::kEnd) break;
      }
    }
  }
  return 0;
}
