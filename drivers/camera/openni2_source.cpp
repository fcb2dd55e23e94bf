#include "drivers/camera/openni2_source.hpp"

#include <OpenNI.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <opencv2/core.hpp>
#include <tuple>
#include <vector>

namespace splatmap {
namespace {

/// Longest single wait in OpenNI, so interrupt() takes effect within it, ms.
constexpr int kWaitSliceMs = 50;

/// OpenNI's last error text (it comes with a leading tab and trailing newline), prefixed.
std::string oni_error(const std::string& what) {
  std::string text = openni::OpenNI::getExtendedError();
  const size_t first = text.find_first_not_of(" \t\r\n");
  const size_t last = text.find_last_not_of(" \t\r\n");
  text = first == std::string::npos ? "no details" : text.substr(first, last - first + 1);
  return "openni2: " + what + ": " + text;
}

/// Of the modes in `formats`, the one closest in size (then rate, then format order).
Result<openni::VideoMode> closest_mode(const openni::SensorInfo& sensor,
                                       const std::vector<openni::PixelFormat>& formats,
                                       const CameraConfig& config, const std::string& what) {
  const openni::Array<openni::VideoMode>& modes = sensor.getSupportedVideoModes();
  std::tuple<int, double, size_t> best{0, 0.0, 0};
  int best_index = -1;
  for (int i = 0; i < modes.getSize(); ++i) {
    const openni::VideoMode& m = modes[i];
    for (size_t f = 0; f < formats.size(); ++f) {
      if (m.getPixelFormat() != formats[f]) continue;
      const std::tuple<int, double, size_t> score{std::abs(m.getResolutionX() - config.width) +
                                                      std::abs(m.getResolutionY() - config.height),
                                                  std::abs(m.getFps() - config.fps), f};
      if (best_index < 0 || score < best) {
        best = score;
        best_index = i;
      }
    }
  }
  if (best_index < 0) {
    return Error{ErrorCode::kInvalidArgument,
                 "openni2: the " + what + " stream offers no supported pixel format"};
  }
  return modes[best_index];
}

class Openni2Source final : public FrameSource, public openni::OpenNI::DeviceDisconnectedListener {
 public:
  ~Openni2Source() override;
  Status open(const std::string& uri, const CameraConfig& config);

  ReadResult next(RgbdFrame& frame) override;
  void interrupt() override;
  std::string device_state() const override;
  const SourceInfo& info() const override { return info_; }
  void onDeviceDisconnected(const openni::DeviceInfo* device) override;

 private:
  Status open_stream(openni::VideoStream& stream, openni::SensorType sensor,
                     const std::vector<openni::PixelFormat>& formats, const std::string& what);
  void set_camera();
  ReadResult wait_gone();
  Status convert(const openni::VideoFrameRef& f, bool is_depth);
  void fill(RgbdFrame& frame);
  void set_state(const std::string& state);
  ReadResult end();
  void stop_streams();

  CameraConfig config_;
  SourceInfo info_;
  std::string uri_;
  bool initialized_ = false;
  bool listening_ = false;
  bool is_file_ = false;
  bool streaming_ = false;  // streams started and not yet stopped
  openni::Device device_;
  openni::VideoStream depth_;
  openni::VideoStream color_;
  double depth_unit_m_ = 0.001;
  cv::Mat rgb_, depth_m_;
  std::optional<uint64_t> color_us_, depth_us_;  // timestamps of the images held, device µs
  std::optional<uint64_t> first_us_;
  double first_t_s_ = 0.0;
  int64_t index_ = 0;

  std::atomic<bool> interrupted_{false};
  std::atomic<bool> gone_{false};
  mutable std::mutex mutex_;  // guards state_; with cv_, the interruptible wait while gone
  std::condition_variable cv_;
  std::string state_ = "opening";
};

Openni2Source::~Openni2Source() {
  if (listening_) openni::OpenNI::removeDeviceDisconnectedListener(this);
  // Streams are destroyed only here; the end of a stream (and an interrupted next()) only
  // stops them: the Dummy driver crashed when a stream was destroyed right after stop().
  stop_streams();
  depth_.destroy();
  color_.destroy();
  device_.close();
  if (initialized_) openni::OpenNI::shutdown();
}

Status Openni2Source::open_stream(openni::VideoStream& stream, openni::SensorType sensor,
                                  const std::vector<openni::PixelFormat>& formats,
                                  const std::string& what) {
  const openni::SensorInfo* sensor_info = device_.getSensorInfo(sensor);
  if (sensor_info == nullptr || stream.create(device_, sensor) != openni::STATUS_OK) {
    return Error{ErrorCode::kInvalidArgument, "openni2: " + uri_ + " has no " + what + " stream"};
  }
  auto mode = closest_mode(*sensor_info, formats, config_, what);
  if (!mode) return mode.error();
  if (stream.setVideoMode(*mode) != openni::STATUS_OK) {
    return Error{ErrorCode::kIoError, oni_error(what + " mode")};
  }
  streaming_ = true;  // stop_streams() copes with a stream that did not start
  if (stream.start() != openni::STATUS_OK) {
    return Error{ErrorCode::kIoError, oni_error(what + " start")};
  }
  return std::nullopt;
}

void Openni2Source::set_camera() {
  const openni::VideoMode mode = color_.getVideoMode();
  PinholeCamera& c = info_.camera;
  c.width = mode.getResolutionX();
  c.height = mode.getResolutionY();
  c.fx = c.width / (2.0 * std::tan(color_.getHorizontalFieldOfView() / 2.0));
  c.fy = c.height / (2.0 * std::tan(color_.getVerticalFieldOfView() / 2.0));
  c.cx = (c.width - 1) / 2.0;
  c.cy = (c.height - 1) / 2.0;
  c.distortion = {};
  info_.nominal_rate_hz = mode.getFps();
}

Status Openni2Source::open(const std::string& uri, const CameraConfig& config) {
  config_ = config;
  uri_ = uri.empty() ? "any device" : uri;
  info_.name = "openni2:" + uri;
  if (openni::OpenNI::initialize() != openni::STATUS_OK) {
    return Error{ErrorCode::kDeviceGone, oni_error("initialize")};
  }
  initialized_ = true;
  if (device_.open(uri.empty() ? openni::ANY_DEVICE : uri.c_str()) != openni::STATUS_OK) {
    return Error{ErrorCode::kDeviceGone, oni_error("cannot open " + uri_)};
  }
  is_file_ = device_.isFile();
  if (is_file_ && device_.getPlaybackControl() != nullptr) {
    // OpenNI: speed -1 delivers the recording's frames as fast as they are read.
    const float speed =
        config_.playback_speed > 0.0 ? static_cast<float>(config_.playback_speed) : -1.0f;
    device_.getPlaybackControl()->setSpeed(speed);
    device_.getPlaybackControl()->setRepeatEnabled(false);
  }
  if (Status s = open_stream(depth_, openni::SENSOR_DEPTH,
                             {openni::PIXEL_FORMAT_DEPTH_1_MM, openni::PIXEL_FORMAT_DEPTH_100_UM},
                             "depth")) {
    return s;
  }
  if (Status s =
          open_stream(color_, openni::SENSOR_COLOR, {openni::PIXEL_FORMAT_RGB888}, "colour")) {
    return s;
  }
  const openni::VideoMode depth_mode = depth_.getVideoMode();
  depth_unit_m_ = depth_mode.getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4 : 1e-3;
  if (device_.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR)) {
    device_.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
  }
  device_.setDepthColorSyncEnabled(true);  // not every device supports it; pairing copes
  set_camera();
  if (depth_mode.getResolutionX() != info_.camera.width ||
      depth_mode.getResolutionY() != info_.camera.height) {
    return Error{ErrorCode::kInvalidArgument,
                 "openni2: " + uri_ + ": depth " + std::to_string(depth_mode.getResolutionX()) +
                     "x" + std::to_string(depth_mode.getResolutionY()) + " differs from colour " +
                     std::to_string(info_.camera.width) + "x" +
                     std::to_string(info_.camera.height)};
  }
  if (is_file_ && device_.getPlaybackControl() != nullptr) {
    const int n = device_.getPlaybackControl()->getNumberOfFrames(color_);
    if (n > 0) info_.num_frames = n;
  }
  listening_ = openni::OpenNI::addDeviceDisconnectedListener(this) == openni::STATUS_OK;
  set_state("streaming");
  return std::nullopt;
}

Status Openni2Source::convert(const openni::VideoFrameRef& f, bool is_depth) {
  const int w = f.getWidth();
  const int h = f.getHeight();
  const int stride = f.getStrideInBytes();
  if (f.getData() == nullptr || f.getDataSize() < stride * h) {
    return Error{ErrorCode::kWrongSize, "openni2: " + uri_ + ": short " +
                                            (is_depth ? std::string("depth") : "colour") +
                                            " frame " + std::to_string(f.getFrameIndex())};
  }
  void* data = const_cast<void*>(f.getData());  // cv::Mat header only: never written
  if (is_depth) {
    cv::Mat(h, w, CV_16UC1, data, stride).convertTo(depth_m_, CV_32F, depth_unit_m_);
    depth_us_ = f.getTimestamp();
  } else {
    cv::Mat(h, w, CV_8UC3, data, stride).copyTo(rgb_);
    color_us_ = f.getTimestamp();
  }
  return std::nullopt;
}

void Openni2Source::fill(RgbdFrame& frame) {
  if (!first_us_) {
    first_us_ = *color_us_;
    first_t_s_ =
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  frame.index = index_++;
  frame.t_s = first_t_s_ + static_cast<double>(*color_us_ - *first_us_) * 1e-6;
  rgb_.copyTo(frame.rgb);
  depth_m_.copyTo(frame.depth_m);
  frame.mask.release();
  frame.camera = info_.camera;
  frame.T_w_c_gt.reset();
  color_us_.reset();
  depth_us_.reset();
}

ReadResult Openni2Source::wait_gone() {
  set_state("gone");
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, std::chrono::milliseconds(config_.read_timeout_ms),
               [this] { return interrupted_.load(); });
  if (interrupted_) return end();
  return counted(
      ReadResult::skipped({ErrorCode::kDeviceGone, "openni2: " + uri_ + " disconnected"}));
}

ReadResult Openni2Source::next(RgbdFrame& frame) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.read_timeout_ms);
  openni::VideoStream* streams[] = {&depth_, &color_};
  const auto tolerance_us = static_cast<int64_t>(config_.pair_tolerance_s * 1e6);
  while (!interrupted_) {
    if (gone_) return wait_gone();
    int ready = -1;
    const openni::Status st = openni::OpenNI::waitForAnyStream(streams, 2, &ready, kWaitSliceMs);
    if (st != openni::STATUS_OK) {
      if (std::chrono::steady_clock::now() < deadline) continue;
      if (is_file_) return end();
      set_state("stalled");
      return counted(ReadResult::skipped(
          {ErrorCode::kIoError, "openni2: " + uri_ + ": no frame within " +
                                    std::to_string(config_.read_timeout_ms) + " ms"}));
    }
    openni::VideoFrameRef f;
    if (streams[ready]->readFrame(&f) != openni::STATUS_OK) continue;
    if (Status s = convert(f, ready == 0)) return counted(ReadResult::skipped(*s));
    if (!color_us_ || !depth_us_) continue;
    const int64_t dt_us = static_cast<int64_t>(*color_us_) - static_cast<int64_t>(*depth_us_);
    if (std::abs(dt_us) > tolerance_us) {  // keep the newer image, wait for its partner
      (dt_us > 0 ? depth_us_ : color_us_).reset();
      continue;
    }
    set_state("streaming");
    fill(frame);
    return counted(ReadResult::frame());
  }
  return end();
}

ReadResult Openni2Source::end() {
  stop_streams();
  set_state("stopped");
  return counted(ReadResult::end());
}

void Openni2Source::stop_streams() {
  if (!streaming_) return;
  depth_.stop();
  color_.stop();
  streaming_ = false;
}

void Openni2Source::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  cv_.notify_all();
}

std::string Openni2Source::device_state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

void Openni2Source::set_state(const std::string& state) {
  std::lock_guard<std::mutex> lock(mutex_);
  state_ = state;
}

void Openni2Source::onDeviceDisconnected(const openni::DeviceInfo* device) {
  if (device != nullptr && std::strcmp(device->getUri(), device_.getDeviceInfo().getUri()) != 0) {
    return;
  }
  gone_ = true;
}

}  // namespace

Result<std::unique_ptr<FrameSource>> open_openni2_source(const std::string& uri,
                                                         const CameraConfig& config) {
  auto source = std::make_unique<Openni2Source>();
  if (Status s = source->open(uri, config)) return *s;
  return std::unique_ptr<FrameSource>(std::move(source));
}

}  // namespace splatmap
