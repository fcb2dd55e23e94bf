#pragma once
// Replays a recorded source at its own pace: in real-time mode each frame is handed out when as
// much wall time has passed since the first delivered frame as its timestamp says (divided by a
// speed factor); in as-fast-as-possible mode frames pass straight through.

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>

#include "drivers/frame_source.hpp"

namespace splatmap {

struct PacingConfig {
  /// true: deliver frames at their timestamps' spacing; false: as fast as the source reads.
  bool real_time = true;
  /// Playback speed in real-time mode (2 = twice as fast as recorded); must be > 0.
  double speed = 1.0;

  /// Checks the fields; the error names the field and its bound.
  Status validate() const;
};

/// Wraps another source. Skipped frames and the end pass through without waiting. stats() counts
/// the inner source's results (FrameSource::stats() is not virtual, so this source counts every
/// result it forwards; they match the inner source's own counters).
class PacedSource : public FrameSource {
 public:
  /// `config` must validate (checked).
  PacedSource(std::unique_ptr<FrameSource> inner, const PacingConfig& config);

  ReadResult next(RgbdFrame& frame) override;
  /// Ends a wait for the next frame's time at once (and interrupts the inner source).
  void interrupt() override;
  const SourceInfo& info() const override { return inner_->info(); }
  std::string device_state() const override { return inner_->device_state(); }

 private:
  using Clock = std::chrono::steady_clock;

  std::mutex mutex_;  // guards interrupted_ for the wait below
  std::condition_variable wake_;
  bool interrupted_ = false;

  std::unique_ptr<FrameSource> inner_;
  PacingConfig config_;
  std::optional<Clock::time_point> first_wall_;  // when the first frame was delivered
  double first_t_s_ = 0.0;                       // its timestamp
};

}  // namespace splatmap
