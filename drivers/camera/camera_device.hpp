#pragma once
// The thin line between camera drivers and hardware: one video stream of a device (a V4L2 node,
// a libcamera camera, an OpenNI2 stream) as an interface, so everything above it (format
// negotiation, conversion, pairing, registration, reconnect with backoff) is tested here with a
// scripted implementation. Implementations only talk to the hardware API.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/common/status.hpp"

namespace splatmap::camera {

/// One pixel format / size / rate a device offers.
struct StreamMode {
  uint32_t fourcc = 0;  ///< V4L2 fourcc, e.g. v4l2_fourcc('Y','U','Y','V'), 'Z16 '
  int width = 0;
  int height = 0;
  double fps = 0.0;
};

/// What a stream is asked for; zero fields mean "any".
struct StreamRequest {
  std::vector<uint32_t> fourccs;  ///< acceptable formats, preferred first
  int width = 0;
  int height = 0;
  double fps = 0.0;
};

/// One captured buffer; `bytes` stays valid until the next read() or close().
struct RawFrame {
  std::span<const uint8_t> bytes;
  int64_t t_ns = 0;  ///< capture time, CLOCK_MONOTONIC nanoseconds
  int stride = 0;    ///< bytes per row
  uint32_t sequence = 0;
};

enum class ReadOutcome : uint8_t {
  kFrame,    ///< `frame` holds a buffer
  kTimeout,  ///< nothing within the timeout (the device may be stalled)
  kGone,     ///< the device vanished (unplugged): close() and reopen later
};

class CameraDevice {
 public:
  virtual ~CameraDevice() = default;
  /// Opens the device; kDeviceGone (with what was found instead) when it does not exist.
  virtual Status open() = 0;
  /// The modes the open device offers (for negotiation and error messages).
  virtual std::vector<StreamMode> modes() const = 0;
  /// Configures `mode` and starts streaming.
  virtual Status start(const StreamMode& mode) = 0;
  virtual ReadOutcome read(RawFrame& frame, int timeout_ms) = 0;
  virtual void close() = 0;
  /// e.g. "/dev/video4 (Intel RealSense D435, colour)".
  virtual std::string name() const = 0;
};

/// Picks the first mode matching the request (formats in preference order, then exact size and
/// the nearest rate at or above it). The error (kInvalidArgument) lists what the device offers.
Result<StreamMode> choose_mode(const std::vector<StreamMode>& offered,
                               const StreamRequest& request, const std::string& device_name);

/// "YUYV", "Z16 " ... of a fourcc.
std::string fourcc_text(uint32_t fourcc);

}  // namespace splatmap::camera
