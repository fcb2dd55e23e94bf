// libFuzzer harness: a sensor_msgs/Image mask as the daemon's DDS reader receives it (any
// field values; Cyclone has deserialised the CDR) into the mask inbox and out to a frame.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "service/bus/dds_convert.hpp"
#include "service/bus/mask_inbox.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 13) return 0;
  uint32_t width = 0, height = 0, step = 0;
  std::memcpy(&width, data, 4);
  std::memcpy(&height, data + 4, 4);
  std::memcpy(&step, data + 8, 4);
  // Small sides mostly, oversized ones sometimes.
  if ((data[12] & 0x80) == 0) {
    width %= 96;
    height %= 96;
    step %= 128;
  }
  static const char* const kEncodings[] = {"mono8", "8UC1", "rgb8", "", "mono16"};
  std::string encoding = kEncodings[data[12] % 5];
  std::vector<uint8_t> pixels(data + 13, data + size);
  sensor_msgs_msg_dds__Image_ msg{};
  msg.header.stamp = splatmap::bus::to_ros_time(1.0);
  msg.width = width, msg.height = height, msg.step = step;
  msg.encoding = encoding.data();
  msg.data = {static_cast<uint32_t>(pixels.size()), static_cast<uint32_t>(pixels.size()),
              pixels.empty() ? nullptr : pixels.data(), false};
  static splatmap::bus::MaskInbox inbox(4);
  if (!splatmap::bus::put_mask_image(msg, inbox)) {
    cv::Mat out(12, 16, CV_32FC1);
    (void)inbox.take(1.0, 0.001, 0.0, out);
  }
  return 0;
}
