#include "service/bus/lcmlog_source.hpp"

#include <sys/stat.h>
#include <sys/types.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <lcm/lcm-cpp.hpp>

#include "drivers/dataset/paced_source.hpp"
#include "service/bus/lcm_convert.hpp"

namespace splatmap::bus {
namespace {

constexpr char kLcmLogPrefix[] = "lcmlog:";

std::string quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

// An LCM log event: the magic number, then eventnum and timestamp (int64), channel and data
// lengths (int32), all big-endian, then the channel name and the data.
constexpr uint32_t kEventMagic = 0xEDA1DA01u;
constexpr int kEventHeaderBytes = 4 + 8 + 8 + 4 + 4;
constexpr int kMaxChannelBytes = 1000;  // liblcm refuses longer channel names

int32_t big_endian_i32(const uint8_t* p) {
  return static_cast<int32_t>((uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) |
                              (uint32_t{p[2]} << 8) | uint32_t{p[3]});
}

/// Size of the open file in bytes, -1 if it cannot be read.
int64_t file_bytes(std::FILE* f) {
  struct stat st {};
  return fstat(fileno(f), &st) == 0 ? static_cast<int64_t>(st.st_size) : -1;
}

/// Why the event at the file's position (after LCM's scan for the next magic number) is not one
/// that liblcm's reader may be given, or "" when it is. liblcm trusts the declared lengths: it
/// allocates data length + 1 bytes (INT32_MAX overflows, the allocation fails and fread then
/// writes through a null pointer: a crash), and a length past the end makes it read the rest of
/// the file as this event, so every later event is lost. Leaves the file at the magic number of
/// a good event, one byte past it for a bad one (the next scan resyncs on the next event), and
/// at the end when no magic number follows. `magic_at` is set to the event's offset (-1: none).
std::string check_next_event(std::FILE* f, off_t& magic_at) {
  magic_at = -1;
  uint32_t window = 0;
  for (int c = 0; window != kEventMagic;) {
    if ((c = std::fgetc(f)) == EOF) return "";  // no further event: liblcm returns none either
    window = (window << 8) | static_cast<uint32_t>(c);
  }
  magic_at = ftello(f) - 4;
  std::array<uint8_t, kEventHeaderBytes - 4> header{};
  const bool whole_header = std::fread(header.data(), 1, header.size(), f) == header.size();
  const int64_t channel_len = big_endian_i32(header.data() + 16);
  const int64_t data_len = big_endian_i32(header.data() + 20);
  const int64_t end = static_cast<int64_t>(magic_at) + kEventHeaderBytes + channel_len + data_len;
  std::string why;
  if (!whole_header) {
    why = "its header is cut short";
  } else if (channel_len <= 0 || channel_len >= kMaxChannelBytes || data_len < 0 ||
             data_len == INT32_MAX) {
    why = "it declares a channel name of " + std::to_string(channel_len) + " bytes and " +
          std::to_string(data_len) + " bytes of data";
  } else if (end > file_bytes(f)) {
    why = "it declares " + std::to_string(data_len) + " bytes of data, past the end of the log";
  }
  fseeko(f, why.empty() ? magic_at : magic_at + 1, SEEK_SET);
  return why;
}

}  // namespace

LcmLogSource::LcmLogSource(std::filesystem::path path, std::string channel)
    : path_(std::move(path)),
      channel_(std::move(channel)),
      msg_(std::make_unique<splatmap_lcm::rgbd_frame_t>()) {}

LcmLogSource::~LcmLogSource() = default;

Result<std::unique_ptr<LcmLogSource>> LcmLogSource::open(const std::filesystem::path& path,
                                                         const std::string& channel) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return Error{ErrorCode::kMissingFile, "LCM log " + quoted(path) + " does not exist"};
  }
  if (std::filesystem::is_directory(path, ec)) {
    return Error{ErrorCode::kUnreadable, "LCM log " + quoted(path) + " is a directory"};
  }
  std::unique_ptr<LcmLogSource> source(new LcmLogSource(path, channel));
  if (auto err = source->reopen()) return *err;
  RgbdFrame frames[2];
  int found = 0;
  for (ReadResult r; found < 2 && (r = source->read(frames[found])).status != ReadStatus::kEnd;) {
    if (r.status == ReadStatus::kFrame) ++found;
  }
  if (found == 0) {
    return Error{ErrorCode::kParseError,
                 "LCM log " + quoted(path) + " holds no valid rgbd_frame_t on channel " + channel};
  }
  SourceInfo& info = source->info_;
  info.name = kLcmLogPrefix + path.string();
  info.camera = frames[0].camera;
  info.has_ground_truth = frames[0].T_w_c_gt.has_value();
  if (found == 2 && frames[1].t_s > frames[0].t_s) {
    info.nominal_rate_hz = 1.0 / (frames[1].t_s - frames[0].t_s);
  }
  if (auto err = source->reopen()) return *err;  // back to the first event
  return source;
}

Status LcmLogSource::reopen() {
  log_ = std::make_unique<lcm::LogFile>(path_.string(), "r");
  after_bad_event_ = false;
  if (log_->good()) return std::nullopt;
  return Error{ErrorCode::kUnreadable,
               "cannot read LCM log " + quoted(path_) + ": " + std::strerror(errno)};
}

ReadResult LcmLogSource::next(RgbdFrame& frame) { return counted(read(frame)); }

ReadResult LcmLogSource::read(RgbdFrame& frame) {
  for (;;) {
    std::FILE* file = log_->getFilePtr();
    const off_t start = ftello(file);
    off_t magic_at = -1;
    const std::string bad_event = check_next_event(file, magic_at);
    if (!bad_event.empty()) {
      after_bad_event_ = true;
      return ReadResult::skipped(Error{
          ErrorCode::kParseError, "LCM log " + quoted(path_) + ": the event at offset " +
                                      std::to_string(magic_at) + " is not whole (" + bad_event +
                                      "; log cut short or corrupt), skipped to the next event"});
    }
    const lcm::LogEvent* event = log_->readNextEvent();
    if (event == nullptr) {
      // The reader gives up on bytes that do not form a whole event; past them it resyncs on
      // the next event's magic number, so only the end of the file ends the log. After a bad
      // event (reported above) the bytes up to the end are its own.
      if (start < 0 || start >= file_bytes(file) || after_bad_event_) {
        return ReadResult::end();
      }
      return ReadResult::skipped(
          Error{ErrorCode::kParseError, "LCM log " + quoted(path_) + ": bytes from offset " +
                                            std::to_string(start) +
                                            " are not a whole event (log cut short or corrupt)"});
    }
    after_bad_event_ = false;
    if (event->channel != channel_) continue;
    const std::string where =
        "LCM log " + quoted(path_) + " event " + std::to_string(event->eventnum) + ": ";
    if (auto err = decode_lcm_frame(event->data, event->datalen, *msg_)) {
      return ReadResult::skipped(
          Error{err->code, where + err->detail + " (channel " + channel_ + ")"});
    }
    if (auto err = from_lcm_frame(*msg_, frame)) {
      return ReadResult::skipped(Error{err->code, where + err->detail});
    }
    return ReadResult::frame();
  }
}

LcmLogWriter::LcmLogWriter(std::filesystem::path path, std::string channel)
    : path_(std::move(path)), channel_(std::move(channel)) {}

LcmLogWriter::~LcmLogWriter() = default;

Result<std::unique_ptr<LcmLogWriter>> LcmLogWriter::open(const std::filesystem::path& path,
                                                         const std::string& channel) {
  std::unique_ptr<LcmLogWriter> writer(new LcmLogWriter(path, channel));
  writer->log_ = std::make_unique<lcm::LogFile>(path.string(), "w");
  if (!writer->log_->good()) {
    return Error{ErrorCode::kIoError,
                 "cannot create LCM log " + quoted(path) + ": " + std::strerror(errno)};
  }
  return writer;
}

Status LcmLogWriter::write(const RgbdFrame& frame) {
  SPLATMAP_CHECK(log_ != nullptr, "LcmLogWriter::write after close");
  Result<splatmap_lcm::rgbd_frame_t> msg = to_lcm_frame(frame);
  if (!msg) return msg.error();
  const int size = msg->getEncodedSize();
  buffer_.resize(static_cast<size_t>(size));
  SPLATMAP_CHECK(msg->encode(buffer_.data(), 0, size) == size, "rgbd_frame_t encode failed");
  lcm::LogEvent event;
  event.eventnum = frames_written_;
  event.timestamp = msg->utime;
  event.channel = channel_;
  event.datalen = size;
  event.data = buffer_.data();
  if (log_->writeEvent(&event) != 0) {
    return Error{ErrorCode::kIoError,
                 "writing LCM log " + quoted(path_) + " failed: " + std::strerror(errno)};
  }
  ++frames_written_;
  return std::nullopt;
}

Status LcmLogWriter::close() {
  if (log_ == nullptr) return std::nullopt;
  std::FILE* file = log_->getFilePtr();
  const bool ok = std::fflush(file) == 0 && std::ferror(file) == 0;
  const int flush_errno = errno;
  log_.reset();
  if (ok) return std::nullopt;
  return Error{ErrorCode::kIoError,
               "writing LCM log " + quoted(path_) + " failed: " + std::strerror(flush_errno)};
}

Result<std::unique_ptr<FrameSource>> open_any_source(const SourceConfig& config) {
  const std::string& spec = config.spec;
  const std::string prefix = kLcmLogPrefix;
  if (spec.rfind(prefix, 0) != 0) return open_source(config);
  if (auto err = config.pacing.validate()) return *err;
  const std::string path = spec.substr(prefix.size());
  if (path.empty()) {
    return Error{ErrorCode::kInvalidArgument, "source '" + spec + "' needs a path: lcmlog:FILE"};
  }
  Result<std::unique_ptr<LcmLogSource>> log = LcmLogSource::open(path);
  if (!log) return log.error();
  std::unique_ptr<FrameSource> source = std::move(log).value();
  if (config.pacing.real_time) {
    source = std::make_unique<PacedSource>(std::move(source), config.pacing);
  }
  return source;
}

}  // namespace splatmap::bus
