#pragma once
// One V4L2 capture node (/dev/videoN) as a CameraDevice: mmap streaming over the
// <linux/videodev2.h> ioctls, nothing else. Everything above it (negotiation, conversion,
// pairing, reconnect) lives in CameraRgbdSource and is tested with a scripted device.

#include <cstddef>
#include <string>
#include <vector>

#include "drivers/camera/camera_device.hpp"

namespace splatmap::camera {

class V4l2Device : public CameraDevice {
 public:
  /// `path`: the node, e.g. "/dev/video4". Nothing is opened until open().
  explicit V4l2Device(std::string path);
  ~V4l2Device() override;
  V4l2Device(const V4l2Device&) = delete;
  V4l2Device& operator=(const V4l2Device&) = delete;

  /// Opens the node (non-blocking), checks it captures video by streaming I/O and lists its
  /// modes. A missing node is kDeviceGone naming the path and the /dev/video* nodes that exist.
  Status open() override;
  std::vector<StreamMode> modes() const override { return modes_; }
  /// S_FMT + S_PARM, then 4 mmap buffers queued and STREAMON.
  Status start(const StreamMode& mode) override;
  /// poll() up to `timeout_ms`, then DQBUF; the buffer read last time is queued again first.
  ReadOutcome read(RawFrame& frame, int timeout_ms) override;
  void close() override;
  std::string name() const override;

 private:
  struct Buffer {
    void* data = nullptr;
    size_t length = 0;
  };

  Status map_buffers();
  void unmap_buffers();
  Error ioctl_error(const char* request) const;

  std::string path_;
  std::string card_;  ///< the driver's card name, once open
  int fd_ = -1;
  std::vector<StreamMode> modes_;
  std::vector<Buffer> buffers_;
  int held_buffer_ = -1;  ///< index of the buffer the caller holds (queued again on next read)
  int stride_ = 0;
  bool streaming_ = false;
};

/// The /dev/video* nodes that exist, sorted (for error messages).
std::vector<std::string> list_video_nodes();

}  // namespace splatmap::camera
