#include "drivers/camera/libcamera_device.hpp"

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>

namespace splatmap::camera {
namespace {

namespace lc = libcamera;

/// Rate reported for modes when the camera does not say its frame-duration limits, Hz.
constexpr double kAssumedFps = 30.0;

/// libcamera formats use DRM naming (little-endian words): its RGB888 is B,G,R in memory, which
/// V4L2 calls BGR24, and its BGR888 is V4L2's RGB24.
struct FormatPair {
  lc::PixelFormat pixel;
  uint32_t fourcc;
};
const std::array<FormatPair, 4> kFormats = {{
    {lc::formats::BGR888, V4L2_PIX_FMT_RGB24},
    {lc::formats::RGB888, V4L2_PIX_FMT_BGR24},
    {lc::formats::YUYV, V4L2_PIX_FMT_YUYV},
    {lc::formats::MJPEG, V4L2_PIX_FMT_MJPEG},
}};

uint32_t to_fourcc(const lc::PixelFormat& pixel) {
  for (const FormatPair& f : kFormats) {
    if (f.pixel == pixel) return f.fourcc;
  }
  return 0;
}

lc::PixelFormat to_pixel(uint32_t fourcc) {
  for (const FormatPair& f : kFormats) {
    if (f.fourcc == fourcc) return f.pixel;
  }
  return {};
}

/// libcamera allows one CameraManager per process: devices share it while any is open.
std::shared_ptr<lc::CameraManager> shared_manager(Status& error) {
  static std::mutex mutex;
  static std::weak_ptr<lc::CameraManager> weak;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto manager = weak.lock()) return manager;
  auto manager = std::make_shared<lc::CameraManager>();
  if (const int r = manager->start(); r < 0) {
    error = Error{ErrorCode::kDeviceGone,
                  std::string("libcamera: camera manager did not start: ") + std::strerror(-r)};
    return nullptr;
  }
  weak = manager;
  return manager;
}

double max_fps(const lc::Camera& camera) {
  const auto it = camera.controls().find(&lc::controls::FrameDurationLimits);
  if (it == camera.controls().end()) return kAssumedFps;
  const int64_t min_us = it->second.min().get<int64_t>();
  return min_us > 0 ? 1e6 / static_cast<double>(min_us) : kAssumedFps;
}

struct Mapping {
  void* address = nullptr;
  size_t length = 0;
};

class LibcameraDevice final : public CameraDevice {
 public:
  explicit LibcameraDevice(std::string camera_id) : id_(std::move(camera_id)) {}
  ~LibcameraDevice() override { close(); }

  Status open() override;
  std::vector<StreamMode> modes() const override { return modes_; }
  Status start(const StreamMode& mode) override;
  ReadOutcome read(RawFrame& frame, int timeout_ms) override;
  void close() override;
  std::string name() const override {
    return "libcamera:" + (camera_ ? camera_->id() : id_) + " (colour)";
  }

 private:
  Status acquire_camera();
  void list_modes();
  Status configure(const StreamMode& mode);
  Status map_buffer(const lc::FrameBuffer& buffer);
  void on_request_completed(lc::Request* request);
  void on_disconnected();

  std::string id_;
  std::shared_ptr<lc::CameraManager> manager_;
  std::shared_ptr<lc::Camera> camera_;
  bool acquired_ = false;
  bool started_ = false;
  std::vector<StreamMode> modes_;
  std::unique_ptr<lc::CameraConfiguration> config_;
  lc::Stream* stream_ = nullptr;
  int stride_ = 0;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  std::vector<Mapping> maps_;
  std::map<const lc::FrameBuffer*, std::span<const uint8_t>> data_;
  lc::Request* held_ = nullptr;  // returned by the last read(), requeued by the next

  std::mutex mutex_;  // guards done_ and gone_ (written from libcamera's thread)
  std::condition_variable cv_;
  std::deque<lc::Request*> done_;
  bool gone_ = false;
};

Status LibcameraDevice::open() {
  close();
  Status error;
  manager_ = shared_manager(error);
  if (!manager_) return error;
  if ((error = acquire_camera())) {
    camera_.reset();  // cameras go before the manager
    manager_.reset();
    return error;
  }
  gone_ = false;
  camera_->disconnected.connect(this, &LibcameraDevice::on_disconnected);
  camera_->requestCompleted.connect(this, &LibcameraDevice::on_request_completed);
  list_modes();
  return std::nullopt;
}

Status LibcameraDevice::acquire_camera() {
  const auto cameras = manager_->cameras();
  if (cameras.empty()) return Error{ErrorCode::kDeviceGone, "libcamera: no cameras"};
  camera_ = id_.empty() ? cameras.front() : manager_->get(id_);
  if (!camera_) {
    std::string found;
    for (const auto& c : cameras) found += (found.empty() ? "" : ", ") + c->id();
    return Error{ErrorCode::kDeviceGone, "libcamera: no camera '" + id_ + "'; found: " + found};
  }
  if (camera_->acquire() < 0) {
    return Error{ErrorCode::kIoError, "libcamera: camera " + camera_->id() + " is in use"};
  }
  acquired_ = true;
  return std::nullopt;
}

void LibcameraDevice::list_modes() {
  modes_.clear();
  const auto config = camera_->generateConfiguration({lc::StreamRole::VideoRecording});
  if (!config || config->empty()) return;
  const lc::StreamFormats& formats = config->at(0).formats();
  const double fps = max_fps(*camera_);
  for (const lc::PixelFormat& pixel : formats.pixelformats()) {
    const uint32_t fourcc = to_fourcc(pixel);
    if (fourcc == 0) continue;
    std::vector<lc::Size> sizes = formats.sizes(pixel);
    if (sizes.empty()) sizes.push_back(formats.range(pixel).max);
    for (const lc::Size& s : sizes) {
      modes_.push_back({fourcc, static_cast<int>(s.width), static_cast<int>(s.height), fps});
    }
  }
}

Status LibcameraDevice::configure(const StreamMode& mode) {
  config_ = camera_->generateConfiguration({lc::StreamRole::VideoRecording});
  if (!config_ || config_->empty()) {
    return Error{ErrorCode::kIoError, name() + ": no video configuration"};
  }
  lc::StreamConfiguration& sc = config_->at(0);
  sc.pixelFormat = to_pixel(mode.fourcc);
  sc.size = lc::Size(static_cast<unsigned>(mode.width), static_cast<unsigned>(mode.height));
  const std::string asked = sc.toString();
  const auto validation = config_->validate();
  if (validation == lc::CameraConfiguration::Invalid || sc.pixelFormat != to_pixel(mode.fourcc) ||
      sc.size.width != unsigned(mode.width) || sc.size.height != unsigned(mode.height)) {
    return Error{ErrorCode::kInvalidArgument,
                 name() + ": asked " + asked + ", the camera offers " + sc.toString()};
  }
  if (const int r = camera_->configure(config_.get()); r < 0) {
    return Error{ErrorCode::kIoError, name() + ": configure failed: " + std::strerror(-r)};
  }
  stream_ = sc.stream();
  stride_ = static_cast<int>(sc.stride);
  return std::nullopt;
}

Status LibcameraDevice::map_buffer(const lc::FrameBuffer& buffer) {
  const auto& planes = buffer.planes();
  const int fd = planes[0].fd.get();
  size_t extent = 0;
  for (const auto& p : planes) {
    if (p.fd.get() == fd) extent = std::max<size_t>(extent, size_t{p.offset} + p.length);
  }
  void* address = mmap(nullptr, extent, PROT_READ, MAP_SHARED, fd, 0);
  if (address == MAP_FAILED) {
    return Error{ErrorCode::kIoError, name() + ": mmap failed: " + std::strerror(errno)};
  }
  maps_.push_back({address, extent});
  data_[&buffer] = {static_cast<const uint8_t*>(address) + planes[0].offset, planes[0].length};
  return std::nullopt;
}

Status LibcameraDevice::start(const StreamMode& mode) {
  if (!camera_) return Error{ErrorCode::kInvalidArgument, name() + ": start() before open()"};
  if (Status s = configure(mode)) return s;
  allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
  if (allocator_->allocate(stream_) < 0) {
    return Error{ErrorCode::kIoError, name() + ": buffer allocation failed"};
  }
  for (const auto& buffer : allocator_->buffers(stream_)) {
    if (Status s = map_buffer(*buffer)) return s;
    std::unique_ptr<lc::Request> request = camera_->createRequest();
    if (!request || request->addBuffer(stream_, buffer.get()) < 0) {
      return Error{ErrorCode::kIoError, name() + ": request creation failed"};
    }
    requests_.push_back(std::move(request));
  }
  lc::ControlList controls(lc::controls::controls);
  const auto& info = camera_->controls();
  if (mode.fps > 0 && info.find(&lc::controls::FrameDurationLimits) != info.end()) {
    const auto duration_us = static_cast<int64_t>(1e6 / mode.fps);
    const std::array<int64_t, 2> limits = {duration_us, duration_us};
    controls.set(lc::controls::FrameDurationLimits, lc::Span<const int64_t, 2>(limits));
  }
  if (const int r = camera_->start(&controls); r < 0) {
    return Error{ErrorCode::kIoError, name() + ": start failed: " + std::strerror(-r)};
  }
  started_ = true;
  for (const auto& request : requests_) camera_->queueRequest(request.get());
  return std::nullopt;
}

ReadOutcome LibcameraDevice::read(RawFrame& frame, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (true) {
    if (held_ != nullptr && started_) {
      held_->reuse(lc::Request::ReuseBuffers);
      camera_->queueRequest(held_);
    }
    held_ = nullptr;
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_until(lock, deadline, [this] { return gone_ || !done_.empty(); })) {
      return ReadOutcome::kTimeout;
    }
    if (gone_) return ReadOutcome::kGone;
    held_ = done_.front();
    done_.pop_front();
    lock.unlock();
    if (held_->status() != lc::Request::RequestComplete) continue;
    const lc::FrameBuffer* buffer = held_->findBuffer(stream_);
    const lc::FrameMetadata& md = buffer->metadata();
    if (md.status != lc::FrameMetadata::FrameSuccess) continue;
    const std::span<const uint8_t> whole = data_.at(buffer);
    frame.bytes = whole.first(std::min<size_t>(whole.size(), md.planes()[0].bytesused));
    const auto sensor_ns = held_->metadata().get(lc::controls::SensorTimestamp);
    frame.t_ns = sensor_ns ? *sensor_ns : static_cast<int64_t>(md.timestamp);
    frame.stride = stride_;
    frame.sequence = md.sequence;
    return ReadOutcome::kFrame;
  }
}

void LibcameraDevice::on_request_completed(lc::Request* request) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_.push_back(request);
  }
  cv_.notify_one();
}

void LibcameraDevice::on_disconnected() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    gone_ = true;
  }
  cv_.notify_one();
}

void LibcameraDevice::close() {
  if (camera_) {
    if (started_) camera_->stop();
    camera_->requestCompleted.disconnect(this);
    camera_->disconnected.disconnect(this);
  }
  started_ = false;
  held_ = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_.clear();
  }
  requests_.clear();
  for (const Mapping& m : maps_) munmap(m.address, m.length);
  maps_.clear();
  data_.clear();
  if (allocator_ && stream_ != nullptr) allocator_->free(stream_);
  allocator_.reset();
  stream_ = nullptr;
  config_.reset();
  if (camera_ && acquired_) camera_->release();
  acquired_ = false;
  camera_.reset();
  manager_.reset();
}

}  // namespace

std::unique_ptr<CameraDevice> make_libcamera_device(const std::string& camera_id) {
  return std::make_unique<LibcameraDevice>(camera_id);
}

}  // namespace splatmap::camera
