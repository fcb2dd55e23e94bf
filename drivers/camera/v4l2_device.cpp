#include "drivers/camera/v4l2_device.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <utility>

namespace splatmap::camera {
namespace {

constexpr uint32_t kBufferCount = 4;  // mmap buffers: enough to ride out a slow consumer

int xioctl(int fd, unsigned long request, void* arg) {
  int r = 0;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

int64_t monotonic_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double interval_fps(const v4l2_fract& interval) {
  return interval.numerator == 0 ? 0.0
                                 : static_cast<double>(interval.denominator) / interval.numerator;
}

/// Frame rates the node offers for one format and size (discrete list, or the ends of a range).
std::vector<double> enum_rates(int fd, uint32_t fourcc, uint32_t width, uint32_t height) {
  std::vector<double> rates;
  v4l2_frmivalenum ival{};
  ival.pixel_format = fourcc;
  ival.width = width;
  ival.height = height;
  for (ival.index = 0; xioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &ival) == 0; ++ival.index) {
    if (ival.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      rates.push_back(interval_fps(ival.discrete));
      continue;
    }
    rates.push_back(interval_fps(ival.stepwise.min));  // shortest interval: highest rate
    rates.push_back(interval_fps(ival.stepwise.max));
    break;
  }
  return rates;
}

/// Sizes the node offers for one format (discrete list, or the ends of a range).
std::vector<std::pair<uint32_t, uint32_t>> enum_sizes(int fd, uint32_t fourcc) {
  std::vector<std::pair<uint32_t, uint32_t>> sizes;
  v4l2_frmsizeenum size{};
  size.pixel_format = fourcc;
  for (size.index = 0; xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &size) == 0; ++size.index) {
    if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
      sizes.emplace_back(size.discrete.width, size.discrete.height);
      continue;
    }
    sizes.emplace_back(size.stepwise.min_width, size.stepwise.min_height);
    sizes.emplace_back(size.stepwise.max_width, size.stepwise.max_height);
    break;
  }
  return sizes;
}

std::vector<StreamMode> enum_modes(int fd) {
  std::vector<StreamMode> modes;
  v4l2_fmtdesc desc{};
  desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (desc.index = 0; xioctl(fd, VIDIOC_ENUM_FMT, &desc) == 0; ++desc.index) {
    for (const auto& [w, h] : enum_sizes(fd, desc.pixelformat)) {
      for (double fps : enum_rates(fd, desc.pixelformat, w, h)) {
        modes.push_back({desc.pixelformat, static_cast<int>(w), static_cast<int>(h), fps});
      }
    }
  }
  return modes;
}

Error missing_node_error(const std::string& path) {
  const std::vector<std::string> nodes = list_video_nodes();
  std::string found;
  for (const std::string& node : nodes) found += (found.empty() ? "" : ", ") + node;
  return Error{ErrorCode::kDeviceGone, path + ": no such device (video nodes present: " +
                                           (found.empty() ? std::string("none") : found) + ")"};
}

}  // namespace

std::vector<std::string> list_video_nodes() {
  std::vector<std::string> nodes;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string file = entry.path().filename().string();
    if (file.rfind("video", 0) == 0) nodes.push_back(entry.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

V4l2Device::V4l2Device(std::string path) : path_(std::move(path)) {}

V4l2Device::~V4l2Device() { close(); }

std::string V4l2Device::name() const { return card_.empty() ? path_ : path_ + " (" + card_ + ")"; }

Error V4l2Device::ioctl_error(const char* request) const {
  const int err = errno;
  const ErrorCode code =
      (err == ENODEV || err == EIO) ? ErrorCode::kDeviceGone : ErrorCode::kIoError;
  return Error{code, name() + ": " + request + " failed: " + std::strerror(err)};
}

Status V4l2Device::open() {
  close();
  fd_ = ::open(path_.c_str(), O_RDWR | O_NONBLOCK);
  if (fd_ < 0) {
    const int err = errno;
    if (err == ENOENT || err == ENODEV || err == ENXIO) return missing_node_error(path_);
    return Error{ErrorCode::kIoError, path_ + ": cannot open: " + std::strerror(err)};
  }
  v4l2_capability cap{};
  if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) {
    Error e = ioctl_error("VIDIOC_QUERYCAP (not a V4L2 node?)");
    close();
    return e;
  }
  const uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
    close();
    return Error{
        ErrorCode::kInvalidArgument,
        path_ + ": not a video capture node with streaming I/O (metadata or output node?)"};
  }
  card_ = reinterpret_cast<const char*>(cap.card);
  modes_ = enum_modes(fd_);
  return std::nullopt;
}

Status V4l2Device::start(const StreamMode& mode) {
  if (fd_ < 0) return Error{ErrorCode::kInvalidArgument, path_ + ": start() before open()"};
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.pixelformat = mode.fourcc;
  fmt.fmt.pix.width = static_cast<uint32_t>(mode.width);
  fmt.fmt.pix.height = static_cast<uint32_t>(mode.height);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) return ioctl_error("VIDIOC_S_FMT");
  if (fmt.fmt.pix.pixelformat != mode.fourcc || static_cast<int>(fmt.fmt.pix.width) != mode.width ||
      static_cast<int>(fmt.fmt.pix.height) != mode.height) {
    return Error{ErrorCode::kInvalidArgument,
                 name() + ": asked for " + fourcc_text(mode.fourcc) + " " +
                     std::to_string(mode.width) + "x" + std::to_string(mode.height) + ", got " +
                     fourcc_text(fmt.fmt.pix.pixelformat) + " " +
                     std::to_string(fmt.fmt.pix.width) + "x" + std::to_string(fmt.fmt.pix.height)};
  }
  stride_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  if (mode.fps > 0.0) {
    // Best effort: nodes without frame-rate control keep their own rate.
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe = {1000, static_cast<uint32_t>(std::lround(mode.fps * 1000))};
    xioctl(fd_, VIDIOC_S_PARM, &parm);
  }
  if (auto err = map_buffers()) return err;
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) != 0) return ioctl_error("VIDIOC_STREAMON");
  streaming_ = true;
  return std::nullopt;
}

Status V4l2Device::map_buffers() {
  v4l2_requestbuffers req{};
  req.count = kBufferCount;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) != 0) return ioctl_error("VIDIOC_REQBUFS");
  if (req.count == 0) return Error{ErrorCode::kIoError, name() + ": the driver gave no buffers"};
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &buf) != 0) return ioctl_error("VIDIOC_QUERYBUF");
    void* data = ::mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (data == MAP_FAILED) return ioctl_error("mmap");
    buffers_.push_back({data, buf.length});
    if (xioctl(fd_, VIDIOC_QBUF, &buf) != 0) return ioctl_error("VIDIOC_QBUF");
  }
  return std::nullopt;
}

void V4l2Device::unmap_buffers() {
  for (const Buffer& b : buffers_) ::munmap(b.data, b.length);
  buffers_.clear();
  held_buffer_ = -1;
}

ReadOutcome V4l2Device::read(RawFrame& frame, int timeout_ms) {
  if (fd_ < 0 || !streaming_) return ReadOutcome::kGone;
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  if (held_buffer_ >= 0) {
    buf.index = static_cast<uint32_t>(held_buffer_);
    if (xioctl(fd_, VIDIOC_QBUF, &buf) != 0) return ReadOutcome::kGone;
    held_buffer_ = -1;
  }
  pollfd pfd{fd_, POLLIN, 0};
  int n = 0;
  do {
    n = ::poll(&pfd, 1, timeout_ms);
  } while (n < 0 && errno == EINTR);
  if (n == 0) return ReadOutcome::kTimeout;
  if (n < 0) return ReadOutcome::kGone;
  if (xioctl(fd_, VIDIOC_DQBUF, &buf) != 0) {
    return errno == EAGAIN ? ReadOutcome::kTimeout : ReadOutcome::kGone;
  }
  held_buffer_ = static_cast<int>(buf.index);
  const Buffer& b = buffers_[buf.index];
  frame.bytes = {static_cast<const uint8_t*>(b.data), std::min<size_t>(buf.bytesused, b.length)};
  frame.stride = stride_;
  frame.sequence = buf.sequence;
  const bool monotonic =
      (buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  frame.t_ns = monotonic ? static_cast<int64_t>(buf.timestamp.tv_sec) * 1'000'000'000 +
                               static_cast<int64_t>(buf.timestamp.tv_usec) * 1000
                         : monotonic_now_ns();
  return ReadOutcome::kFrame;
}

void V4l2Device::close() {
  if (fd_ < 0) return;
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  unmap_buffers();
  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  xioctl(fd_, VIDIOC_REQBUFS, &req);  // count 0 frees the driver's buffers
  ::close(fd_);
  fd_ = -1;
}

}  // namespace splatmap::camera
