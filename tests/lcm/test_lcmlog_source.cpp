// LCM logs of RGB-D frames: a recording replays bit for bit; bad events are skipped with typed
// errors and counted; a log cut in the middle of an event ends cleanly; opening errors name the
// path; open_any_source routes specs.

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <iterator>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "drivers/synthetic/synthetic_source.hpp"
#include "service/bus/lcm_convert.hpp"
#include "service/bus/lcmlog_source.hpp"
#include "tests/lcm/lcm_test_util.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

/// Records every frame of a synthetic scene to `path`; returns the frames.
std::vector<RgbdFrame> record_synthetic(const fs::path& path, int frames) {
  SyntheticSource source(test::small_synthetic(frames));
  auto writer = bus::LcmLogWriter::open(path);
  EXPECT_TRUE(writer) << writer.error().to_string();
  std::vector<RgbdFrame> out;
  RgbdFrame frame;
  while (source.next(frame).status == ReadStatus::kFrame) {
    EXPECT_FALSE((*writer)->write(frame));
    RgbdFrame copy = frame;
    copy.rgb = frame.rgb.clone(), copy.depth_m = frame.depth_m.clone();
    copy.mask = frame.mask.clone();
    out.push_back(std::move(copy));
  }
  EXPECT_FALSE((*writer)->close());
  EXPECT_EQ((*writer)->frames_written(), frames);
  return out;
}

std::unique_ptr<FrameSource> open_log(const fs::path& path, bool real_time = false) {
  SourceConfig config;
  config.spec = "lcmlog:" + path.string();
  config.pacing.real_time = real_time;
  auto source = bus::open_any_source(config);
  EXPECT_TRUE(source) << source.error().to_string();
  return source ? std::move(source).value() : nullptr;
}

TEST(LcmLogSource, RecordThenReplayIsBitExact) {
  const fs::path path = test::temp_path("replay.lcmlog");
  const std::vector<RgbdFrame> recorded = record_synthetic(path, 20);
  ASSERT_FALSE(recorded.front().mask.empty());  // the walking person: masks travel too
  auto source = open_log(path);
  ASSERT_TRUE(source);
  EXPECT_EQ(source->info().name, "lcmlog:" + path.string());
  EXPECT_EQ(source->info().camera.width, 160);
  EXPECT_EQ(source->info().camera.fx, recorded[0].camera.fx);
  EXPECT_TRUE(source->info().has_ground_truth);
  EXPECT_DOUBLE_EQ(source->info().nominal_rate_hz, 30.0);
  RgbdFrame frame;
  for (const RgbdFrame& expected : recorded) {
    ASSERT_EQ(source->next(frame).status, ReadStatus::kFrame);
    test::expect_same_frame(expected, frame);
  }
  EXPECT_EQ(source->next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(source->stats().frames_delivered, 20);
  EXPECT_EQ(source->stats().frames_skipped, 0);
  fs::remove(path);
}

// fr1's lens distortion leaves a border without data (RgbdFrame::no_data) that tracking, mapping
// and PSNR leave out; the log carries it, so the replay leaves out the same pixels.
TEST(LcmLogSource, RecordedTumSourceReplaysWithItsNoDataBorder) {
  SKIP_WITHOUT_DATA("tum_fr1_rpy_f200-299");
  SourceConfig config;
  config.spec = "tum:" + test::data_path("tum_fr1_rpy_f200-299").string();
  auto tum = bus::open_any_source(config);
  ASSERT_TRUE(tum) << tum.error().to_string();
  const fs::path path = test::temp_path("tum.lcmlog");
  auto writer = bus::LcmLogWriter::open(path);
  ASSERT_TRUE(writer) << writer.error().to_string();
  std::vector<RgbdFrame> recorded;
  RgbdFrame frame;
  for (int i = 0; i < 3 && (*tum)->next(frame).status == ReadStatus::kFrame; ++i) {
    ASSERT_FALSE((*writer)->write(frame));
    ASSERT_FALSE(frame.no_data.empty());
    ASSERT_GT(cv::countNonZero(frame.no_data), 0);
    RgbdFrame copy = frame;
    copy.rgb = frame.rgb.clone(), copy.depth_m = frame.depth_m.clone();
    copy.no_data = frame.no_data.clone();
    recorded.push_back(std::move(copy));
  }
  ASSERT_FALSE((*writer)->close());
  ASSERT_EQ(recorded.size(), 3u);
  auto source = open_log(path);
  ASSERT_TRUE(source);
  for (const RgbdFrame& expected : recorded) {
    ASSERT_EQ(source->next(frame).status, ReadStatus::kFrame);
    test::expect_same_frame(expected, frame);
  }
  fs::remove(path);
}

TEST(LcmLogSource, TruncatedLogEndsCleanlyAfterTheWholeFrames) {
  const fs::path path = test::temp_path("cut.lcmlog");
  const std::vector<RgbdFrame> recorded = record_synthetic(path, 5);
  const uintmax_t size = fs::file_size(path);
  fs::resize_file(path, size * 7 / 10);  // 3.5 events: the 4th is cut in its pixel data
  auto source = open_log(path);
  ASSERT_TRUE(source);
  RgbdFrame frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source->next(frame).status, ReadStatus::kFrame);
    test::expect_same_frame(recorded[i], frame);
  }
  const ReadResult cut = source->next(frame);
  ASSERT_EQ(cut.status, ReadStatus::kSkipped);
  EXPECT_EQ(cut.error->code, ErrorCode::kParseError);
  EXPECT_NE(cut.error->detail.find("cut short"), std::string::npos) << cut.error->detail;
  EXPECT_EQ(source->next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(source->next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(source->stats().frames_delivered, 3);
  EXPECT_EQ(source->stats().skipped(ErrorCode::kParseError), 1);
  fs::remove(path);
}

/// Offsets of the events of a log that holds only whole events (from their declared lengths).
std::vector<size_t> event_offsets(const std::string& bytes) {
  const auto be32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<uint8_t>(bytes[at + i]);
    return v;
  };
  std::vector<size_t> out;
  for (size_t at = 0; at + 28 <= bytes.size(); at += 28 + be32(at + 20) + be32(at + 24)) {
    EXPECT_EQ(be32(at), 0xEDA1DA01u);
    out.push_back(at);
  }
  return out;
}

void put_be32(std::string& bytes, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<char>(v >> (24 - 8 * i));
}

// liblcm's reader trusts an event's lengths: INT32_MAX made it write through a null pointer
// (a segfault), and a length past the end made it take the rest of the file, losing every
// later frame. Each such event is now one skip, and the frames after it are still read.
TEST(LcmLogSource, CorruptEventLengthsAreSkippedAndTheNextEventsStillRead) {
  const fs::path path = test::temp_path("lengths.lcmlog");
  const std::vector<RgbdFrame> recorded = record_synthetic(path, 4);
  std::string original;
  {
    std::ifstream in(path, std::ios::binary);
    original.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::vector<size_t> events = event_offsets(original);
  ASSERT_EQ(events.size(), 4u);
  struct Case {
    const char* what;
    size_t field;  // offset in the event: 20 channel length, 24 data length
    uint32_t value;
  };
  for (const Case& c :
       {Case{"data length INT32_MAX", 24, 0x7FFFFFFFu},
        Case{"data length past the end", 24, static_cast<uint32_t>(original.size())},
        Case{"negative data length", 24, 0x80000000u}, Case{"channel length 5000", 20, 5000u}}) {
    SCOPED_TRACE(c.what);
    std::string bytes = original;
    put_be32(bytes, events[1] + c.field, c.value);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    auto source = open_log(path);
    ASSERT_TRUE(source);
    RgbdFrame frame;
    ASSERT_EQ(source->next(frame).status, ReadStatus::kFrame);
    test::expect_same_frame(recorded[0], frame);
    const ReadResult bad = source->next(frame);
    ASSERT_EQ(bad.status, ReadStatus::kSkipped);
    EXPECT_EQ(bad.error->code, ErrorCode::kParseError);
    EXPECT_NE(bad.error->detail.find("offset " + std::to_string(events[1])), std::string::npos)
        << bad.error->detail;
    for (int i = 2; i < 4; ++i) {
      ASSERT_EQ(source->next(frame).status, ReadStatus::kFrame) << i;
      test::expect_same_frame(recorded[i], frame);
    }
    EXPECT_EQ(source->next(frame).status, ReadStatus::kEnd);
    EXPECT_EQ(source->stats().frames_delivered, 3);
    EXPECT_EQ(source->stats().frames_skipped, 1);
  }
  fs::remove(path);
}

void write_event(lcm::LogFile& log, const std::string& channel, std::vector<uint8_t> data) {
  lcm::LogEvent e;
  e.eventnum = 0;
  e.timestamp = 0;
  e.channel = channel;
  e.datalen = static_cast<int32_t>(data.size());
  e.data = data.data();
  ASSERT_EQ(log.writeEvent(&e), 0);
}

std::vector<uint8_t> encode(const splatmap_lcm::rgbd_frame_t& m) {
  std::vector<uint8_t> data(static_cast<size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(data.data(), 0, static_cast<int>(data.size())), m.getEncodedSize());
  return data;
}

TEST(LcmLogSource, BadEventsAreSkippedWithTypedErrorsOtherChannelsIgnored) {
  const fs::path path = test::temp_path("bad.lcmlog");
  SyntheticSource synthetic(test::small_synthetic(1));
  RgbdFrame good;
  ASSERT_EQ(synthetic.next(good).status, ReadStatus::kFrame);
  const auto msg = bus::to_lcm_frame(good);
  ASSERT_TRUE(msg);
  {
    lcm::LogFile log(path.string(), "w");
    ASSERT_TRUE(log.good());
    write_event(log, bus::kRgbdChannel, {1, 2, 3, 4, 5, 6, 7, 8, 9});  // not an rgbd_frame_t
    write_event(log, "SPLATMAP_POSE", {1, 2, 3});                      // another channel
    splatmap_lcm::rgbd_frame_t wrong = *msg;
    wrong.rgb_size = 12;
    wrong.rgb.resize(12);
    write_event(log, bus::kRgbdChannel, encode(wrong));
    std::vector<uint8_t> cut = encode(*msg);
    cut.resize(cut.size() / 2);  // a whole event whose message is cut short
    write_event(log, bus::kRgbdChannel, cut);
    write_event(log, bus::kRgbdChannel, encode(*msg));
  }
  auto source = open_log(path);
  ASSERT_TRUE(source);
  RgbdFrame frame;
  ReadResult r = source->next(frame);
  ASSERT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_EQ(r.error->code, ErrorCode::kParseError);
  EXPECT_NE(r.error->detail.find(path.string()), std::string::npos);
  r = source->next(frame);
  ASSERT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_EQ(r.error->code, ErrorCode::kWrongSize);
  EXPECT_NE(r.error->detail.find("rgbd_frame_t.rgb"), std::string::npos) << r.error->detail;
  r = source->next(frame);
  ASSERT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_EQ(r.error->code, ErrorCode::kParseError);
  ASSERT_EQ(source->next(frame).status, ReadStatus::kFrame);
  test::expect_same_frame(good, frame);
  EXPECT_EQ(source->next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(source->stats().frames_skipped, 3);
  EXPECT_EQ(source->stats().skipped(ErrorCode::kParseError), 2);
  EXPECT_EQ(source->stats().skipped(ErrorCode::kWrongSize), 1);
  fs::remove(path);
}

Error open_error(const std::string& spec) {
  SourceConfig config;
  config.spec = spec;
  auto source = bus::open_any_source(config);
  EXPECT_FALSE(source) << spec;
  return source ? Error{} : source.error();
}

TEST(LcmLogSource, OpenErrorsNameThePath) {
  Error e = open_error("lcmlog:/nonexistent_splatmap/x.lcmlog");
  EXPECT_EQ(e.code, ErrorCode::kMissingFile);
  EXPECT_NE(e.detail.find("/nonexistent_splatmap/x.lcmlog"), std::string::npos);
  const fs::path dir = test::temp_path("dir");
  fs::create_directories(dir);
  e = open_error("lcmlog:" + dir.string());
  EXPECT_EQ(e.code, ErrorCode::kUnreadable);
  EXPECT_NE(e.detail.find(dir.string()), std::string::npos);
  const fs::path empty = dir / "empty.lcmlog";
  std::ofstream(empty).close();
  e = open_error("lcmlog:" + empty.string());
  EXPECT_EQ(e.code, ErrorCode::kParseError);
  EXPECT_NE(e.detail.find("no valid rgbd_frame_t"), std::string::npos);
  EXPECT_EQ(open_error("lcmlog:").code, ErrorCode::kInvalidArgument);
  fs::remove_all(dir);
}

TEST(LcmLogSource, OtherSpecsGoToTheFactory) {
  EXPECT_EQ(open_error("bogus").code, ErrorCode::kInvalidArgument);
  SourceConfig config;
  config.synthetic = test::small_synthetic(1);
  auto source = bus::open_any_source(config);
  ASSERT_TRUE(source) << source.error().to_string();
  EXPECT_NE(dynamic_cast<SyntheticSource*>(source->get()), nullptr);
}

TEST(LcmLogSource, RealTimeReplayIsPaced) {
  const fs::path path = test::temp_path("paced.lcmlog");
  record_synthetic(path, 2);
  auto source = open_log(path, true);
  ASSERT_TRUE(source);
  EXPECT_NE(dynamic_cast<PacedSource*>(source.get()), nullptr);
  RgbdFrame frame;
  EXPECT_EQ(source->next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(source->next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(source->next(frame).status, ReadStatus::kEnd);
  fs::remove(path);
}

TEST(LcmLogWriter, UnwritablePathIsAnIoErrorNamingIt) {
  auto writer = bus::LcmLogWriter::open("/nonexistent_splatmap/out.lcmlog");
  ASSERT_FALSE(writer);
  EXPECT_EQ(writer.error().code, ErrorCode::kIoError);
  EXPECT_NE(writer.error().detail.find("/nonexistent_splatmap/out.lcmlog"), std::string::npos);
}

TEST(LcmLogWriter, InvalidFrameIsRefused) {
  const fs::path path = test::temp_path("invalid.lcmlog");
  auto writer = bus::LcmLogWriter::open(path);
  ASSERT_TRUE(writer);
  RgbdFrame frame;  // no images
  const Status err = (*writer)->write(frame);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->code, ErrorCode::kCorruptImage);
  EXPECT_EQ((*writer)->frames_written(), 0);
  fs::remove(path);
}

}  // namespace
}  // namespace splatmap
