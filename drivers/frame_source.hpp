#pragma once
// The interface every RGB-D source implements: dataset folders, the synthetic scene, LCM logs and
// live cameras. A source never throws or prints for bad data: it returns kSkipped with a typed
// Error, counts it in stats(), and the next call moves on to the next frame.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "core/common/status.hpp"
#include "core/frame/rgbd_frame.hpp"

namespace splatmap {

enum class ReadStatus {
  kFrame,    ///< `frame` holds a valid new frame
  kSkipped,  ///< this frame was bad and was skipped; see ReadResult::error
  kEnd,      ///< a finite source has no more frames
};

struct ReadResult {
  ReadStatus status = ReadStatus::kEnd;
  std::optional<Error> error;  ///< set when status == kSkipped

  static ReadResult frame() { return {ReadStatus::kFrame, std::nullopt}; }
  static ReadResult end() { return {ReadStatus::kEnd, std::nullopt}; }
  static ReadResult skipped(Error e) { return {ReadStatus::kSkipped, std::move(e)}; }
};

/// Counters a source keeps; the service publishes them on the status topic.
struct SourceStats {
  int64_t frames_delivered = 0;
  int64_t frames_skipped = 0;
  std::array<int64_t, static_cast<size_t>(ErrorCode::kCount)> skipped_by_code{};

  void count(const ReadResult& r);
  int64_t skipped(ErrorCode code) const { return skipped_by_code[static_cast<size_t>(code)]; }
};

struct SourceInfo {
  std::string name;                   ///< e.g. "tum:/data/fr1_rpy"
  PinholeCamera camera;               ///< intrinsics of delivered frames
  std::optional<int64_t> num_frames;  ///< frames in a finite source, if known (bad ones included)
  double nominal_rate_hz = 30.0;      ///< nominal frame rate
  bool has_ground_truth = false;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  /// Reads the next frame into `frame`, reusing its buffers where sizes match.
  virtual ReadResult next(RgbdFrame& frame) = 0;
  /// Thread-safe: makes a next() that is waiting (pacing, a device read) return kEnd soon, and
  /// every later call too. Used to stop a service promptly. Sources whose next() never waits
  /// long need not override it.
  virtual void interrupt() {}
  /// A live device's state for the status topic ("streaming", "reconnecting", ...); empty for
  /// sources without a device. Thread-safe.
  virtual std::string device_state() const { return {}; }
  virtual const SourceInfo& info() const = 0;
  const SourceStats& stats() const { return stats_; }

 protected:
  /// Implementations return through this so every outcome is counted in one place.
  ReadResult counted(ReadResult r) {
    stats_.count(r);
    return r;
  }

 private:
  SourceStats stats_;
};

}  // namespace splatmap
