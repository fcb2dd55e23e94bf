// LcmBus: config validation, a provider that cannot open, and what the bus publishes, read
// back from a file:// event log (exact values; the map assembled from its chunks).

#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include "service/bus/lcm_bus.hpp"
#include "service/bus/lcm_convert.hpp"
#include "tests/lcm/lcm_test_util.hpp"

namespace splatmap {
namespace {

std::string validate_error(const bus::LcmConfig& c) {
  const Status err = c.validate();
  return err ? err->detail : "";
}

TEST(LcmBus, DefaultConfigValidates) { EXPECT_FALSE(bus::LcmConfig{}.validate()); }

TEST(LcmBus, ValidateNamesTheField) {
  bus::LcmConfig c;
  c.url = "";
  EXPECT_EQ(validate_error(c), "bus.lcm.url must not be empty");
  c.url = "http://localhost:7667";
  EXPECT_NE(validate_error(c).find("bus.lcm.url must start with udpm://"), std::string::npos);
  EXPECT_NE(validate_error(c).find("http://localhost:7667"), std::string::npos);
  c.url = "memq://";
  c.map_chunk_gaussians = 0;
  EXPECT_EQ(validate_error(c), "bus.lcm.map_chunk_gaussians must be >= 1, got 0");
  c.map_chunk_gaussians = 1;
  c.status_channel = std::string(64, 'X');
  EXPECT_EQ(validate_error(c), "bus.lcm.status_channel must be at most 63 characters, got 64");
  c.status_channel = "";  // off is fine
  EXPECT_EQ(validate_error(c), "");
}

TEST(LcmBus, OpenRejectsAnInvalidConfig) {
  bus::LcmConfig c;
  c.url = "bogus://x";
  const auto bus = bus::LcmBus::open(c);
  ASSERT_FALSE(bus);
  EXPECT_EQ(bus.error().code, ErrorCode::kInvalidArgument);
}

TEST(LcmBus, OpenFailureNamesTheUrl) {
  bus::LcmConfig c;
  c.url = "file:///nonexistent_splatmap_dir/bus.lcmlog?mode=w";
  const auto bus = bus::LcmBus::open(c);
  ASSERT_FALSE(bus);
  EXPECT_EQ(bus.error().code, ErrorCode::kIoError);
  EXPECT_NE(bus.error().detail.find(c.url), std::string::npos) << bus.error().detail;
}

/// Decoded events of one log, by channel.
struct LogContents {
  std::vector<splatmap_lcm::pose_t> poses;
  std::vector<splatmap_lcm::status_t> statuses;
  std::vector<splatmap_lcm::map_chunk_t> chunks;
  std::vector<std::string> channels;
};

template <class Message>
void decode_into(const lcm::LogEvent& e, std::vector<Message>& out) {
  Message m;
  ASSERT_EQ(m.decode(e.data, 0, e.datalen), e.datalen) << e.channel;
  out.push_back(m);
}

LogContents read_log(const std::filesystem::path& path) {
  LogContents c;
  lcm::LogFile log(path.string(), "r");
  EXPECT_TRUE(log.good());
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    c.channels.push_back(e->channel);
    if (e->channel == "SPLATMAP_POSE") decode_into(*e, c.poses);
    if (e->channel == "SPLATMAP_STATUS") decode_into(*e, c.statuses);
    if (e->channel == "SPLATMAP_MAP") decode_into(*e, c.chunks);
  }
  return c;
}

TEST(LcmBus, PublishesPoseStatusAndChunkedMapToAFileLog) {
  const std::filesystem::path path = test::temp_path("bus.lcmlog");
  bus::LcmConfig c;
  c.url = "file://" + path.string() + "?mode=w";
  c.map_chunk_gaussians = 7;
  Vector6d xi;
  xi << 1.0, 2.0, -0.5, 0.1, 0.2, -0.3;
  const bus::PoseMessage pose{5, 10.125, SE3::exp(xi), TrackingState::kTracking};
  bus::StatusMessage status;
  status.t_s = 10.125, status.frame_index = 5, status.map_size = 30, status.source = "synthetic";
  const bus::MapMessage map{3, 10.0, std::make_shared<GaussianMap>(test::test_map(30, 3))};
  {
    auto lcm_bus = bus::LcmBus::open(c);
    ASSERT_TRUE(lcm_bus) << lcm_bus.error().to_string();
    ASSERT_FALSE((*lcm_bus)->publish_pose(pose));
    ASSERT_FALSE((*lcm_bus)->publish_status(status));
    ASSERT_FALSE((*lcm_bus)->publish_map(map));
  }  // closes the log
  const LogContents log = read_log(path);
  ASSERT_EQ(log.poses.size(), 1u);
  EXPECT_EQ(log.poses[0].utime, 10125000);
  EXPECT_EQ(log.poses[0].pos[2], pose.T_w_c.translation().z());
  EXPECT_EQ(log.poses[0].orientation[0], pose.T_w_c.rotation().w());
  ASSERT_EQ(log.statuses.size(), 1u);
  EXPECT_EQ(log.statuses[0].frame_index, 5);
  EXPECT_EQ(log.statuses[0].map_size, 30);
  EXPECT_EQ(log.statuses[0].source, "synthetic");
  ASSERT_EQ(log.chunks.size(), 5u);  // 30 Gaussians, 7 per chunk
  bus::LcmMapAssembler assembler;
  std::optional<bus::MapMessage> assembled;
  for (const auto& chunk : log.chunks) {
    auto got = assembler.add(chunk);
    ASSERT_TRUE(got) << got.error().to_string();
    if (got->has_value()) assembled = **got;
  }
  ASSERT_TRUE(assembled);
  EXPECT_EQ(assembled->version, 3);
  test::expect_same_map(*assembled->map, *map.map);
  std::filesystem::remove(path);
}

TEST(LcmBus, EmptyChannelIsOff) {
  const std::filesystem::path path = test::temp_path("off.lcmlog");
  bus::LcmConfig c;
  c.url = "file://" + path.string() + "?mode=w";
  c.status_channel = "";
  c.map_channel = "";
  {
    auto lcm_bus = bus::LcmBus::open(c);
    ASSERT_TRUE(lcm_bus) << lcm_bus.error().to_string();
    ASSERT_FALSE((*lcm_bus)->publish_status(bus::StatusMessage{}));
    ASSERT_FALSE((*lcm_bus)->publish_map({1, 0.0, std::make_shared<GaussianMap>(0)}));
    ASSERT_FALSE((*lcm_bus)->publish_pose(bus::PoseMessage{}));
  }
  EXPECT_EQ(read_log(path).channels, std::vector<std::string>{"SPLATMAP_POSE"});
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace splatmap
