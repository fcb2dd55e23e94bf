// A DdsBus publisher in this process and splatmap_dds_probe (SPLATMAP_DDS_PROBE) as a separate
// subscriber process over loopback Cyclone DDS: every pose field and the late-joined snapshot
// arrive exactly.

#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "service/bus/dds_bus.hpp"
#include "service/bus/dds_convert.hpp"
#include "service/io/map_file.hpp"
#include "tests/bus/dds_bus_fixtures.hpp"
#include "tests/support/child_process.hpp"

namespace splatmap {
namespace {

constexpr uint32_t kDomain = 19;  // topics are also made unique per process (isolated_config)
constexpr int kPoses = 20;

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir =
      std::filesystem::path(::testing::TempDir()) / (name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<std::string> probe_argv(const bus::DdsConfig& config, const std::string& extra,
                                    const std::filesystem::path& out) {
  std::vector<std::string> argv = {SPLATMAP_DDS_PROBE,
                                   "--out",
                                   out.string(),
                                   "--domain",
                                   std::to_string(config.domain_id),
                                   "--pose-topic",
                                   config.pose_topic,
                                   "--snapshot-topic",
                                   config.snapshot_topic};
  std::istringstream words(extra);
  for (std::string w; words >> w;) argv.push_back(w);
  return argv;
}

SE3 pose_number(int i) {
  Vector6d xi;
  xi << 0.3 * i, -0.1, 0.05 * i, 0.01 * i, -0.4, 0.2;
  return SE3::exp(xi);
}

TEST(DdsProbe, ReceivesEveryPoseFieldAndTheLateJoinedSnapshot) {
  bus::DdsConfig config = test::isolated_config(kDomain);
  config.map_frame = "world";
  config.snapshot_chunk_gaussians = 1000;
  // A reliable KEEP_LAST writer resends only what its history holds: while the probe is still
  // discovering the writer, a burst longer than pose_history would lose its oldest poses.
  config.pose_history = 32;
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  const GaussianMap first = test::random_map(4500, 1, 21);
  const GaussianMap latest = test::random_map(2500, 1, 22);
  ASSERT_EQ((*bus)->publish_map({1, 3.0, std::make_shared<const GaussianMap>(first)}),
            std::nullopt);
  ASSERT_EQ((*bus)->publish_map({2, 6.5, std::make_shared<const GaussianMap>(latest)}),
            std::nullopt);

  const auto out = fresh_dir("dds_probe");
  test::ChildProcess probe(
      probe_argv(config, "--poses " + std::to_string(kPoses) + " --snapshot --timeout-s 60", out),
      {}, out / "probe.log");
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.pose_topic, 1, 60.0))
      << test::read_text(out / "probe.log");
  std::vector<bus::PoseMessage> sent;
  for (int i = 0; i < kPoses; ++i) {
    sent.push_back({i, 1305031100.0 + 0.033 * i, pose_number(i), TrackingState::kTracking});
    ASSERT_EQ((*bus)->publish_pose(sent.back()), std::nullopt);
  }
  const auto code = probe.wait_for(std::chrono::seconds(90));
  ASSERT_EQ(code, 0) << test::read_text(out / "probe.log");

  std::ifstream poses(out / "poses.txt");
  std::string line;
  for (int i = 0; i < kPoses; ++i) {
    ASSERT_TRUE(std::getline(poses, line)) << "pose " << i;
    std::istringstream in(line);
    std::string stamp, frame;
    double v[7];
    in >> stamp;
    for (double& x : v) in >> x;
    in >> frame;
    const auto t = bus::to_ros_time(sent[i].t_s);
    char want_stamp[32];
    std::snprintf(want_stamp, sizeof(want_stamp), "%" PRId32 ".%09" PRIu32, t.sec, t.nanosec);
    EXPECT_EQ(stamp, want_stamp);
    const Eigen::Vector3d& p = sent[i].T_w_c.translation();
    const Eigen::Quaterniond& q = sent[i].T_w_c.rotation();
    const double want[7] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    for (int k = 0; k < 7; ++k) EXPECT_EQ(v[k], want[k]) << "pose " << i << " value " << k;
    EXPECT_EQ(frame, "world");
  }
  EXPECT_FALSE(std::getline(poses, line)) << "more poses than sent: " << line;

  const auto ply = read_ply_file(out / "snapshot.ply");
  ASSERT_TRUE(ply) << ply.error().to_string();
  test::expect_maps_equal(*ply, latest);
  const auto json = nlohmann::json::parse(test::read_text(out / "snapshot.json"));
  EXPECT_EQ(json["version"], 2);
  EXPECT_EQ(json["total_gaussians"], 2500);
  EXPECT_EQ(json["sh_degree"], 1);
  EXPECT_EQ(json["frame_id"], "world");
  EXPECT_EQ(json["t_s"], 6.5);
}

TEST(DdsProbe, TimesOutWithAMessage) {
  const bus::DdsConfig config = test::isolated_config(kDomain);  // nobody publishes on it
  const auto out = fresh_dir("dds_probe_timeout");
  test::ChildProcess probe(probe_argv(config, "--poses 1 --snapshot --timeout-s 0.5", out), {},
                           out / "probe.log");
  const auto code = probe.wait_for(std::chrono::seconds(30));
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  const std::string log = test::read_text(out / "probe.log");
  EXPECT_NE(log.find("timeout after 0.5 s: 0 of 1 poses, snapshot incomplete"), std::string::npos)
      << log;
}

TEST(DdsProbe, RejectsMissingOut) {
  const auto out = fresh_dir("dds_probe_args");
  test::ChildProcess probe({SPLATMAP_DDS_PROBE, "--poses", "1"}, {}, out / "probe.log");
  const auto code = probe.wait_for(std::chrono::seconds(30));
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 2);
  EXPECT_NE(test::read_text(out / "probe.log").find("--out"), std::string::npos);
}

}  // namespace
}  // namespace splatmap
