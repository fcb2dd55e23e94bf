#pragma once
// RGB-D frames in LCM event logs (the bus format, so a recording replays exactly like a live
// source): LcmLogWriter appends splatmap_lcm.rgbd_frame_t events (`splatmap record`),
// LcmLogSource reads them back as a FrameSource (`--source lcmlog:FILE`), and open_any_source
// opens every source spec, lcmlog: included.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/common/status.hpp"
#include "drivers/frame_source.hpp"
#include "drivers/source_factory.hpp"

namespace lcm {
class LogFile;
}
namespace splatmap_lcm {
class rgbd_frame_t;
}

namespace splatmap::bus {

/// Channel of recorded frames.
inline constexpr char kRgbdChannel[] = "SPLATMAP_RGBD";

/// Reads rgbd_frame_t events on one channel of an LCM log; events on other channels are ignored.
/// A bad event (decode failure, sizes that disagree) is returned as kSkipped (kParseError or
/// kWrongSize) and counted; bytes that do not form a whole event (a log cut short, garbage
/// between events, an event whose declared lengths run past the end) are one kParseError skip;
/// then reading goes on from the next event, and ends with kEnd.
class LcmLogSource : public FrameSource {
 public:
  /// Opens the log and reads its first two frames for info() (camera, rate, ground truth).
  /// Errors name the path: kMissingFile, kUnreadable, kParseError (no valid frame on channel).
  static Result<std::unique_ptr<LcmLogSource>> open(const std::filesystem::path& path,
                                                    const std::string& channel = kRgbdChannel);
  ~LcmLogSource() override;

  ReadResult next(RgbdFrame& frame) override;
  const SourceInfo& info() const override { return info_; }

 private:
  LcmLogSource(std::filesystem::path path, std::string channel);
  Status reopen();
  ReadResult read(RgbdFrame& frame);  // next() without counting

  std::filesystem::path path_;
  std::string channel_;
  std::unique_ptr<lcm::LogFile> log_;
  std::unique_ptr<splatmap_lcm::rgbd_frame_t> msg_;  // decode buffer, reused
  SourceInfo info_;
  bool after_bad_event_ = false;  // the bytes up to the next event belong to a reported one
};

/// Appends frames to an LCM log (lcm::LogFile, mode "w": an existing file is replaced), one
/// rgbd_frame_t event per frame on `channel`, stamped with the frame's utime.
class LcmLogWriter {
 public:
  /// Creates the file; kIoError naming the path if it cannot.
  static Result<std::unique_ptr<LcmLogWriter>> open(const std::filesystem::path& path,
                                                    const std::string& channel = kRgbdChannel);
  ~LcmLogWriter();

  /// Appends one frame. Errors: the frame's own (validate_frame), kIoError if the write fails.
  Status write(const RgbdFrame& frame);
  /// Flushes and closes; kIoError if any write or the flush failed. The destructor closes too,
  /// without reporting.
  Status close();
  int64_t frames_written() const { return frames_written_; }

 private:
  LcmLogWriter(std::filesystem::path path, std::string channel);

  std::filesystem::path path_;
  std::string channel_;
  std::unique_ptr<lcm::LogFile> log_;
  std::vector<uint8_t> buffer_;  // encoded event, reused
  int64_t frames_written_ = 0;
};

/// Opens any source spec: "lcmlog:FILE" opens an LcmLogSource (paced per config.pacing, as
/// open_source paces datasets); every other spec goes to open_source().
Result<std::unique_ptr<FrameSource>> open_any_source(const SourceConfig& config);

}  // namespace splatmap::bus
