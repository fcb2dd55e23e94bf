#include "drivers/camera/camera_rgbd_source.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <utility>

#include "drivers/camera/depth_registration.hpp"

namespace splatmap::camera {
namespace {

constexpr int kMaxStalledReads = 3;  // consecutive read timeouts that count as a vanished device
constexpr double kNominalHfovDeg = 69.0;  // colour HFOV assumed without intrinsics (RealSense D4xx)
constexpr int kPairQueue = 4;             // images kept per stream while waiting for a partner

PinholeCamera nominal_camera(int width, int height) {
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = 0.5 * width / std::tan(0.5 * kNominalHfovDeg * std::numbers::pi / 180.0);
  cam.fy = cam.fx;
  cam.cx = 0.5 * (width - 1);
  cam.cy = 0.5 * (height - 1);
  return cam;
}

/// The colour formats in "auto" preference order with their fourccs.
constexpr std::pair<ColorFormat, uint32_t> kColorFormats[] = {
    {ColorFormat::kRgb24, V4L2_PIX_FMT_RGB24},
    {ColorFormat::kYuyv, V4L2_PIX_FMT_YUYV},
    {ColorFormat::kMjpeg, V4L2_PIX_FMT_MJPEG},
    {ColorFormat::kBgr24, V4L2_PIX_FMT_BGR24},
};

ColorFormat format_of(uint32_t fourcc) {
  for (const auto& [format, f] : kColorFormats) {
    if (f == fourcc) return format;
  }
  return ColorFormat::kYuyv;
}

}  // namespace

std::vector<ColorFormat> requested_color_formats(const std::string& name) {
  std::vector<ColorFormat> formats;
  for (const auto& [format, fourcc] : kColorFormats) {
    if (name == "auto" || name == color_format_name(format)) formats.push_back(format);
  }
  return formats;
}

uint32_t color_format_fourcc(ColorFormat format) {
  for (const auto& [f, fourcc] : kColorFormats) {
    if (f == format) return fourcc;
  }
  return V4L2_PIX_FMT_YUYV;
}

CameraRgbdSource::CameraRgbdSource(const CameraConfig& config, std::unique_ptr<CameraDevice> color,
                                   std::unique_ptr<CameraDevice> depth)
    : config_(config),
      color_(std::move(color)),
      depth_(std::move(depth)),
      pairer_(config.pair_tolerance_s, kPairQueue),
      backoff_s_(config.reconnect_initial_s) {}

CameraRgbdSource::~CameraRgbdSource() { disconnect(); }

Result<std::unique_ptr<CameraRgbdSource>> CameraRgbdSource::open(
    const CameraConfig& config, std::unique_ptr<CameraDevice> color,
    std::unique_ptr<CameraDevice> depth, const std::string& source_name) {
  if (requested_color_formats(config.color_format).empty()) {
    return Error{ErrorCode::kInvalidArgument,
                 "camera.color_format must be auto, rgb24, yuyv, mjpg or bgr24, got '" +
                     config.color_format + "'"};
  }
  std::unique_ptr<CameraRgbdSource> source(
      new CameraRgbdSource(config, std::move(color), std::move(depth)));
  if (auto err = source->init_cameras()) return *err;
  source->info_.name = source_name;
  source->info_.camera = source->color_camera_;
  source->info_.nominal_rate_hz = config.fps;
  if (auto err = source->connect()) {
    if (config.on_absent != "retry") return *err;
    source->disconnect();
    source->state_ = State::kReconnecting;
  } else {
    source->state_ = State::kStreaming;
  }
  return source;
}

Status CameraRgbdSource::init_cameras() {
  const int dw = config_.depth_width > 0 ? config_.depth_width : config_.width;
  const int dh = config_.depth_height > 0 ? config_.depth_height : config_.height;
  auto color_cam = parse_intrinsics(config_.color_intrinsics, config_.width, config_.height,
                                    "camera.color_intrinsics");
  if (!color_cam) return color_cam.error();
  color_camera_ = color_cam->value_or(nominal_camera(config_.width, config_.height));
  if (config_.depth_registered) return std::nullopt;
  auto depth_cam = parse_intrinsics(config_.depth_intrinsics, dw, dh, "camera.depth_intrinsics");
  if (!depth_cam) return depth_cam.error();
  if (!depth_cam->has_value()) {
    return Error{ErrorCode::kInvalidArgument,
                 "camera.depth_intrinsics must be set (fx,fy,cx,cy) when "
                 "camera.depth_registered is false"};
  }
  depth_camera_ = **depth_cam;
  auto T_c_d = parse_extrinsics(config_.depth_to_color, "camera.depth_to_color");
  if (!T_c_d) return T_c_d.error();
  T_c_d_ = *T_c_d;
  return std::nullopt;
}

Status CameraRgbdSource::connect() {
  StreamRequest color_req{{}, config_.width, config_.height, config_.fps};
  for (ColorFormat f : requested_color_formats(config_.color_format)) {
    color_req.fourccs.push_back(color_format_fourcc(f));
  }
  StreamRequest depth_req{{V4L2_PIX_FMT_Z16},
                          config_.depth_width > 0 ? config_.depth_width : config_.width,
                          config_.depth_height > 0 ? config_.depth_height : config_.height,
                          config_.fps};
  if (auto err = color_->open()) return err;
  if (auto err = depth_->open()) return err;
  auto color_mode = choose_mode(color_->modes(), color_req, color_->name());
  if (!color_mode) return color_mode.error();
  auto depth_mode = choose_mode(depth_->modes(), depth_req, depth_->name());
  if (!depth_mode) return depth_mode.error();
  if (auto err = color_->start(*color_mode)) return err;
  if (auto err = depth_->start(*depth_mode)) return err;
  color_mode_ = *color_mode;
  depth_mode_ = *depth_mode;
  color_format_ = format_of(color_mode_.fourcc);
  stalled_reads_ = 0;
  return std::nullopt;
}

void CameraRgbdSource::disconnect() {
  color_->close();
  depth_->close();
  pairer_.reset();
  pending_.reset();
  dropped_seen_ = pairer_.stats().color_dropped;  // images lost in the reset are not skips
}

ReadResult CameraRgbdSource::skip(Error error) {
  ++index_;
  return counted(ReadResult::skipped(std::move(error)));
}

ReadResult CameraRgbdSource::gone(const std::string& why) {
  disconnect();
  {
    std::lock_guard lock(mutex_);
    if (interrupted_) return ReadResult::end();
    state_ = State::kReconnecting;
    attempt_ = 0;
  }
  backoff_s_ = config_.reconnect_initial_s;
  return counted(ReadResult::skipped({ErrorCode::kDeviceGone, why + "; reconnecting"}));
}

ReadResult CameraRgbdSource::reconnect_step() {
  std::unique_lock lock(mutex_);
  const double wait_s = backoff_s_;
  last_wait_s_ = wait_s;
  const bool woken =
      wake_.wait_for(lock, std::chrono::duration<double>(wait_s), [this] { return interrupted_; });
  if (woken) return ReadResult::end();
  ++attempt_;
  const int attempt = attempt_;
  lock.unlock();
  Status err = connect();
  lock.lock();
  if (interrupted_) return ReadResult::end();
  if (err) {
    lock.unlock();
    disconnect();
    backoff_s_ = std::min(backoff_s_ * 2.0, config_.reconnect_max_s);
    return counted(ReadResult::skipped(
        {ErrorCode::kDeviceGone,
         "reconnect attempt " + std::to_string(attempt) + " failed: " + err->detail}));
  }
  state_ = State::kStreaming;
  attempt_ = 0;
  backoff_s_ = config_.reconnect_initial_s;
  return ReadResult::frame();
}

ReadResult CameraRgbdSource::next(RgbdFrame& frame) {
  {
    std::lock_guard lock(mutex_);
    if (interrupted_) return ReadResult::end();
  }
  bool reconnecting = false;
  {
    std::lock_guard lock(mutex_);
    reconnecting = state_ == State::kReconnecting;
  }
  if (reconnecting) {
    ReadResult r = reconnect_step();
    if (r.status != ReadStatus::kFrame) return r;
  }
  for (;;) {
    if (dropped_seen_ < pairer_.stats().color_dropped) {
      ++dropped_seen_;
      return skip({ErrorCode::kMissingDepth, color_->name() +
                                                 ": colour image without a depth image within " +
                                                 std::to_string(config_.pair_tolerance_s) + " s"});
    }
    if (pending_) {
      RgbdPair pair = std::move(*pending_);
      pending_.reset();
      return deliver(pair, frame);
    }
    {
      std::lock_guard lock(mutex_);
      if (interrupted_) return ReadResult::end();
    }
    bool is_gone = false;
    std::string why;
    Status err = read_both(is_gone, why);
    if (is_gone) return gone(why);
    pending_ = pairer_.pop();
    if (err) return skip(*err);
  }
}

ReadResult CameraRgbdSource::deliver(RgbdPair& pair, RgbdFrame& frame) {
  frame.index = index_++;
  frame.t_s = pair.color.t_s;
  frame.rgb = pair.color.image;
  if (config_.depth_registered) {
    frame.depth_m = pair.depth.image;
  } else {
    register_depth_to_color(pair.depth.image, depth_camera_, color_camera_, T_c_d_, frame.depth_m);
  }
  frame.mask.release();
  frame.camera = color_camera_;
  frame.T_w_c_gt.reset();
  return counted(ReadResult::frame());
}

Status CameraRgbdSource::read_both(bool& is_gone, std::string& why) {
  Status color_err = read_stream(true, is_gone, why);
  if (is_gone) return std::nullopt;
  Status depth_err = read_stream(false, is_gone, why);
  return color_err ? color_err : depth_err;
}

bool CameraRgbdSource::handle_outcome(ReadOutcome outcome, const CameraDevice& device,
                                      bool& is_gone, std::string& why) {
  if (outcome == ReadOutcome::kFrame) {
    stalled_reads_ = 0;
    return true;
  }
  if (outcome == ReadOutcome::kGone) {
    is_gone = true;
    why = device.name() + " vanished";
  } else if (++stalled_reads_ >= kMaxStalledReads) {
    is_gone = true;
    why = device.name() + " stalled (" + std::to_string(kMaxStalledReads) + " reads of " +
          std::to_string(config_.read_timeout_ms) + " ms without a frame)";
  }
  return false;
}

Status CameraRgbdSource::read_stream(bool is_color, bool& is_gone, std::string& why) {
  CameraDevice& device = is_color ? *color_ : *depth_;
  RawFrame raw;
  if (!handle_outcome(device.read(raw, config_.read_timeout_ms), device, is_gone, why)) {
    return std::nullopt;
  }
  const double t_s = static_cast<double>(raw.t_ns) * 1e-9;
  double& last_t_s = is_color ? last_color_t_s_ : last_depth_t_s_;
  if (t_s <= last_t_s) {
    return Error{ErrorCode::kNonMonotonicTime, device.name() + ": time " + std::to_string(t_s) +
                                                   " s is not after the previous " +
                                                   std::to_string(last_t_s) + " s"};
  }
  cv::Mat image;
  const StreamMode& mode = is_color ? color_mode_ : depth_mode_;
  Status err =
      is_color
          ? decode_color(color_format_, raw.bytes, mode.width, mode.height, raw.stride, image)
          : decode_z16(raw.bytes, mode.width, mode.height, raw.stride, config_.depth_unit_m, image);
  if (err) return Error{err->code, device.name() + ": " + err->detail};
  last_t_s = t_s;
  if (is_color) {
    pairer_.push_color({t_s, image});
  } else {
    pairer_.push_depth({t_s, image});
  }
  return std::nullopt;
}

void CameraRgbdSource::interrupt() {
  {
    std::lock_guard lock(mutex_);
    interrupted_ = true;
    state_ = State::kStopped;
  }
  wake_.notify_all();
}

std::string CameraRgbdSource::device_state() const {
  std::lock_guard lock(mutex_);
  switch (state_) {
    case State::kStreaming:
      return "streaming";
    case State::kReconnecting:
      return "reconnecting (attempt " + std::to_string(attempt_ + 1) + ")";
    case State::kStopped:
      break;
  }
  return "stopped";
}

double CameraRgbdSource::last_wait_s() const {
  std::lock_guard lock(mutex_);
  return last_wait_s_;
}

}  // namespace splatmap::camera
