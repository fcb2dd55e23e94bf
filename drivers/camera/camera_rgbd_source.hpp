#pragma once
// An RGB-D FrameSource over two camera streams (colour and Z16 depth): negotiates their modes,
// reads both, pairs images by timestamp, converts them to RgbdFrame (registering depth to colour
// when the device does not) and survives unplugging: a vanished or stalled device is closed and
// reopened with exponential backoff while next() keeps returning kSkipped(kDeviceGone).

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "drivers/camera/camera_config.hpp"
#include "drivers/camera/camera_device.hpp"
#include "drivers/camera/frame_pairing.hpp"
#include "drivers/camera/pixel_convert.hpp"
#include "drivers/frame_source.hpp"

namespace splatmap::camera {

class CameraRgbdSource : public FrameSource {
 public:
  /// Parses the intrinsics in `config` and connects both devices. When a device is absent or
  /// offers no usable mode: on_absent "exit" returns that error, "retry" starts reconnecting.
  static Result<std::unique_ptr<CameraRgbdSource>> open(const CameraConfig& config,
                                                        std::unique_ptr<CameraDevice> color,
                                                        std::unique_ptr<CameraDevice> depth,
                                                        const std::string& source_name);
  ~CameraRgbdSource() override;

  ReadResult next(RgbdFrame& frame) override;
  void interrupt() override;
  /// "streaming", "reconnecting (attempt N)" or "stopped".
  std::string device_state() const override;
  const SourceInfo& info() const override { return info_; }

  /// The backoff wait before the latest reopen attempt, s (0 before any); for tests.
  double last_wait_s() const;
  const PairingStats& pairing_stats() const { return pairer_.stats(); }

 private:
  enum class State { kStreaming, kReconnecting, kStopped };

  CameraRgbdSource(const CameraConfig& config, std::unique_ptr<CameraDevice> color,
                   std::unique_ptr<CameraDevice> depth);
  Status init_cameras();
  Status connect();
  void disconnect();
  ReadResult reconnect_step();
  ReadResult gone(const std::string& why);
  /// Reads one image from each stream into the pairer; the first bad image's error, if any.
  Status read_both(bool& gone, std::string& why);
  /// Reads, checks and decodes one image of the colour or depth stream into the pairer.
  Status read_stream(bool is_color, bool& gone, std::string& why);
  bool handle_outcome(ReadOutcome outcome, const CameraDevice& device, bool& gone,
                      std::string& why);
  ReadResult deliver(RgbdPair& pair, RgbdFrame& frame);
  ReadResult skip(Error error);

  CameraConfig config_;
  std::unique_ptr<CameraDevice> color_;
  std::unique_ptr<CameraDevice> depth_;
  SourceInfo info_;
  ColorFormat color_format_ = ColorFormat::kYuyv;
  StreamMode color_mode_;
  StreamMode depth_mode_;
  PinholeCamera color_camera_;
  PinholeCamera depth_camera_;
  SE3 T_c_d_;
  FramePairer pairer_;
  std::optional<RgbdPair> pending_;  ///< a pair held back while a drop is reported first
  int64_t index_ = 0;                ///< frames delivered or skipped so far
  double last_color_t_s_ = -1.0;     ///< capture time of the last colour image accepted
  double last_depth_t_s_ = -1.0;
  int stalled_reads_ = 0;     ///< consecutive read timeouts
  double backoff_s_ = 0.0;    ///< the wait before the next reopen attempt
  int64_t dropped_seen_ = 0;  ///< pairing_stats().color_dropped already reported

  mutable std::mutex mutex_;  // guards state_, attempt_, interrupted_, last_wait_s_
  std::condition_variable wake_;
  State state_ = State::kStopped;
  int attempt_ = 0;  ///< reopen attempts made since the device vanished
  bool interrupted_ = false;
  double last_wait_s_ = 0.0;
};

/// The colour formats config.color_format asks for, preferred first; empty for an unknown name.
std::vector<ColorFormat> requested_color_formats(const std::string& name);
uint32_t color_format_fourcc(ColorFormat format);

}  // namespace splatmap::camera
