// splatmapd end to end on its buses: everything it publishes on LCM (a file:// log) and on
// Cyclone DDS (a separate subscriber process on loopback) is checked field by field against
// what the pipeline produced (the snapshot it leaves on disk); bad frames are skipped, logged
// once and counted on the status channel; a recorded LCM log replays through the daemon.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "core/trajectory/trajectory.hpp"
#include "service/bus/lcm_convert.hpp"
#include "service/io/map_file.hpp"
#include "tests/splatmapd/daemon_fixture.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/data_dir.hpp"

namespace splatmap::test {
namespace {

using namespace std::chrono_literals;

/// What the daemon wrote to its LCM log.
struct LcmCapture {
  Trajectory poses;
  std::vector<bus::StatusMessage> statuses;
  std::optional<bus::MapMessage> last_map;  // the newest complete map
};

LcmCapture read_lcm_log(const std::filesystem::path& path) {
  LcmCapture out;
  lcm::LogFile log(path.string(), "r");
  EXPECT_TRUE(log.good()) << path;
  bus::LcmMapAssembler maps;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    const std::string channel = e->channel;
    if (channel == "SPLATMAP_POSE") {
      splatmap_lcm::pose_t m;
      EXPECT_GE(m.decode(e->data, 0, e->datalen), 0);
      out.poses.push_back({bus::from_utime(m.utime), bus::from_lcm_pose(m)});
    } else if (channel == "SPLATMAP_STATUS") {
      splatmap_lcm::status_t m;
      EXPECT_GE(m.decode(e->data, 0, e->datalen), 0);
      auto status = bus::from_lcm_status(m);
      EXPECT_TRUE(status);
      if (status) out.statuses.push_back(*status);
    } else if (channel == "SPLATMAP_MAP") {
      splatmap_lcm::map_chunk_t m;
      EXPECT_GE(m.decode(e->data, 0, e->datalen), 0);
      auto done = maps.add(m);
      EXPECT_TRUE(done);
      if (done && *done) out.last_map = **done;
    }
  }
  return out;
}

class DaemonBus : public DaemonTest {
 protected:
  nlohmann::json manifest() const { return latest_manifest(); }
  Trajectory snapshot_trajectory() const {
    auto t = parse_tum_trajectory(read_text(latest_dir() / "trajectory.txt"));
    EXPECT_TRUE(t) << t.error().to_string();
    return t ? *t : Trajectory{};
  }
};

void expect_same_poses(const Trajectory& got, const Trajectory& want, const char* what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i].t_s, want[i].t_s, 1e-6) << what << " pose " << i;
    EXPECT_LT((got[i].T_w_c.translation() - want[i].T_w_c.translation()).norm(), 1e-6)
        << what << " pose " << i;
    EXPECT_LT((got[i].T_w_c.inverse() * want[i].T_w_c).log().norm(), 1e-6) << what << " " << i;
  }
}

void expect_same_map(const GaussianMap& a, const GaussianMap& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.sh_degree(), b.sh_degree());
  auto same = [](std::span<const float> x, std::span<const float> y, const char* name) {
    ASSERT_EQ(x.size(), y.size()) << name;
    for (size_t i = 0; i < x.size(); ++i) ASSERT_EQ(x[i], y[i]) << name << "[" << i << "]";
  };
  same(a.means(), b.means(), "means");
  same(a.log_scales(), b.log_scales(), "log_scales");
  same(a.quats(), b.quats(), "quats");
  same(a.opacity_logits(), b.opacity_logits(), "opacity_logits");
  same(a.sh_dc(), b.sh_dc(), "sh_dc");
  same(a.sh_rest(), b.sh_rest(), "sh_rest");
}

TEST_F(DaemonBus, LcmCarriesEveryPoseStatusAndTheFinalMap) {
  ASSERT_EQ(run_daemon({"--config", write_config(base_settings()).string()}), 0) << log_text();
  const LcmCapture lcm = read_lcm_log(lcm_log());
  const Trajectory trajectory = snapshot_trajectory();
  EXPECT_EQ(trajectory.size(), 40u);
  expect_same_poses(lcm.poses, trajectory, "SPLATMAP_POSE vs snapshot trajectory");
  ASSERT_FALSE(lcm.statuses.empty());
  const bus::StatusMessage& last = lcm.statuses.back();
  EXPECT_EQ(last.frames_read, 40);
  EXPECT_EQ(last.frame_index, 39);
  EXPECT_EQ(last.frames_skipped, 0);
  EXPECT_EQ(last.source_state, "ended");
  // The source ended: the map was refined (status "refining" meanwhile) before the final
  // snapshot, and that refined map is the one published and saved.
  const std::string log = log_text();
  EXPECT_NE(log.find("source ended: refining the map over"), std::string::npos) << log;
  const size_t done = log.find("final refinement: ");
  ASSERT_NE(done, std::string::npos) << log;
  EXPECT_GT(std::stoi(log.substr(done + 18)), 0) << log.substr(done, 80);
  int refining = 0;
  for (const bus::StatusMessage& m : lcm.statuses) refining += m.source_state == "refining";
  std::printf("%d of %zu status messages say refining\n", refining, lcm.statuses.size());
  EXPECT_GE(refining, 1);  // published when the state changes, not only on the period
  EXPECT_EQ(last.map_version, manifest()["map_version"].get<int64_t>());
  EXPECT_GT(last.rss_mib, 10.0);
  EXPECT_EQ(last.map_cap, MapBudgetConfig{}.max_gaussians);  // the shipped cap, in force
  EXPECT_GT(last.map_memory.map_copies, 0);
  EXPECT_GT(last.map_memory.rasterizers, 0);
  EXPECT_GT(last.map_memory.keyframes, 0);
  ASSERT_TRUE(lcm.last_map);
  EXPECT_EQ(lcm.last_map->version, manifest()["map_version"].get<int64_t>());
  const auto on_disk = read_ply_file(latest_dir() / "map.ply");
  ASSERT_TRUE(on_disk) << on_disk.error().to_string();
  expect_same_map(*lcm.last_map->map, *on_disk);
}

// The subscriber is another process (tests/bus/dds_probe.cpp), started before the daemon; it
// must see the poses the daemon tracked, and a second one joining after the run (the map is
// latched) must get the final map.
TEST_F(DaemonBus, SeparateDdsSubscriberGetsPosesAndTheLatchedSnapshot) {
  Settings s = base_settings();
  s["source.pacing.real_time"] = "true";  // 1.3 s of frames: the subscriber is matched by then
  s["on_source_end"] = "idle";
  const std::string domain_id = std::to_string(domain());
  ChildProcess early({SPLATMAP_DDS_PROBE, "--domain", domain_id, "--poses", "30", "--timeout-s",
                      "90", "--out", (dir_ / "early").string()},
                     {cyclone_uri()}, dir_ / "early.log");
  auto daemon = start_daemon({"--config", write_config(s).string()});
  const auto early_code = early.wait_for(120s);
  ASSERT_TRUE(early_code) << read_text(dir_ / "early.log");
  ASSERT_EQ(*early_code, 0) << read_text(dir_ / "early.log");
  ASSERT_TRUE(eventually(
      [&] { return log_text().find("serving the last map") != std::string::npos; }, 60s));
  ChildProcess late({SPLATMAP_DDS_PROBE, "--domain", domain_id, "--poses", "0", "--snapshot",
                     "--timeout-s", "60", "--out", (dir_ / "late").string()},
                    {cyclone_uri()}, dir_ / "late.log");
  const auto late_code = late.wait_for(90s);
  daemon->signal(SIGTERM);
  ASSERT_TRUE(daemon->wait_for(60s)) << log_text();
  ASSERT_TRUE(late_code) << read_text(dir_ / "late.log");
  ASSERT_EQ(*late_code, 0) << read_text(dir_ / "late.log");

  // Poses: each one received equals the trajectory entry with the same stamp.
  const Trajectory trajectory = snapshot_trajectory();
  std::string tum_lines;  // the probe's lines are TUM lines plus the frame id
  std::istringstream lines(read_text(dir_ / "early" / "poses.txt"));
  for (std::string line; std::getline(lines, line);) {
    const size_t last = line.rfind(' ');
    ASSERT_EQ(line.substr(last + 1), "map") << line;
    tum_lines += line.substr(0, last) + "\n";
  }
  const auto received = parse_tum_trajectory(tum_lines);
  ASSERT_TRUE(received) << received.error().to_string();
  ASSERT_GE(received->size(), 30u);
  size_t matched = 0;
  for (const StampedPose& p : *received) {
    for (const StampedPose& t : trajectory) {
      if (std::abs(t.t_s - p.t_s) > 1e-6) continue;
      expect_same_poses({p}, {t}, "rt/splatmap/pose");
      ++matched;
    }
  }
  EXPECT_EQ(matched, received->size());
  // Snapshot: the late joiner's map is the one on disk (same version, every float equal).
  const auto info = nlohmann::json::parse(read_text(dir_ / "late" / "snapshot.json"));
  EXPECT_EQ(info["version"].get<int64_t>(), manifest()["map_version"].get<int64_t>());
  const auto got = read_ply_file(dir_ / "late" / "snapshot.ply");
  const auto want = read_ply_file(latest_dir() / "map.ply");
  ASSERT_TRUE(got && want);
  expect_same_map(*got, *want);
}

// A TUM folder with one corrupt colour image and one missing depth file: both are skipped,
// logged once per kind, counted on the status channel; the run completes with a map.
TEST_F(DaemonBus, BadFramesAreSkippedLoggedOnceAndCounted) {
  SKIP_WITHOUT_DATA("tum_fr1_rpy_f200-299");
  const auto src = data_path("tum_fr1_rpy_f200-299");
  const auto tum = dir_ / "tum";
  std::filesystem::create_directories(tum / "rgb");
  std::filesystem::create_directories(tum / "depth");
  for (const char* f : {"rgb.txt", "depth.txt", "camera.yaml", "groundtruth.txt"}) {
    std::filesystem::copy_file(src / f, tum / f);
  }
  std::vector<std::filesystem::path> rgb;
  for (const auto& e : std::filesystem::directory_iterator(src / "rgb")) rgb.push_back(e.path());
  std::sort(rgb.begin(), rgb.end());  // by timestamp: the 6th frame is corrupt
  for (size_t i = 0; i < rgb.size(); ++i) {
    if (i == 5) {
      std::ofstream(tum / "rgb" / rgb[i].filename()) << "not a png";
    } else {
      std::filesystem::create_symlink(rgb[i], tum / "rgb" / rgb[i].filename());
    }
  }
  std::vector<std::filesystem::path> depth;
  for (const auto& e : std::filesystem::directory_iterator(src / "depth")) {
    depth.push_back(e.path());
  }
  std::sort(depth.begin(), depth.end());
  for (size_t i = 0; i < depth.size(); ++i) {  // the 11th depth image is missing
    if (i != 10) std::filesystem::create_symlink(depth[i], tum / "depth" / depth[i].filename());
  }
  Settings s = base_settings();
  s["source.spec"] = "'tum:" + tum.string() + "'";
  s["runner.max_frames"] = "20";
  ASSERT_EQ(run_daemon({"--config", write_config(s).string()}), 0) << log_text();
  const std::string log = log_text();
  size_t logged = 0;
  for (size_t at = log.find("skipping bad frame"); at != std::string::npos;
       at = log.find("skipping bad frame", at + 1)) {
    ++logged;
  }
  EXPECT_EQ(logged, 2u) << "one line per kind of bad frame:\n" << log;
  EXPECT_NE(log.find("corrupt_image"), std::string::npos) << log;
  EXPECT_NE(log.find("missing_file"), std::string::npos) << log;
  const LcmCapture lcm = read_lcm_log(lcm_log());
  ASSERT_FALSE(lcm.statuses.empty());
  EXPECT_EQ(lcm.statuses.back().frames_skipped, 2);
  EXPECT_EQ(lcm.statuses.back().frames_read, 20);
  EXPECT_TRUE(read_ply_file(latest_dir() / "map.ply"));
}

TEST_F(DaemonBus, RecordedLcmLogReplaysThroughTheDaemon) {
  const auto rec = dir_ / "rec.lcmlog";
  const RunResult r = run_shell(std::string("'") + SPLATMAP_CLI + "' record --source synthetic " +
                                "--max-frames 25 --out '" + rec.string() + "' 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(run_daemon({"--config", write_config(base_settings()).string(), "--source",
                        "lcmlog:" + rec.string()}),
            0)
      << log_text();
  EXPECT_EQ(snapshot_trajectory().size(), 25u);
  EXPECT_EQ(read_lcm_log(lcm_log()).poses.size(), 25u);
}

// A recorded log with garbage written over part of it: the frames in the damaged stretch are
// skipped and counted, the rest replays, and the run ends normally with a map.
TEST_F(DaemonBus, DamagedLcmLogReplaysTheIntactFrames) {
  const auto rec = dir_ / "rec.lcmlog";
  const RunResult r = run_shell(std::string("'") + SPLATMAP_CLI + "' record --source synthetic " +
                                "--max-frames 20 --out '" + rec.string() + "' 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  {
    std::fstream f(rec, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(std::filesystem::file_size(rec) / 2));
    const std::string garbage(5000, '\x5a');
    f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  ASSERT_EQ(run_daemon({"--config", write_config(base_settings()).string(), "--source",
                        "lcmlog:" + rec.string()}),
            0)
      << log_text();
  const LcmCapture lcm = read_lcm_log(lcm_log());
  ASSERT_FALSE(lcm.statuses.empty());
  const bus::StatusMessage& last = lcm.statuses.back();
  EXPECT_GE(last.frames_skipped, 1);
  EXPECT_GE(last.frames_read, 10);
  EXPECT_LT(last.frames_read, 20);
  EXPECT_NE(log_text().find("skipping bad frame"), std::string::npos) << log_text();
  EXPECT_TRUE(read_ply_file(latest_dir() / "map.ply"));
}

}  // namespace
}  // namespace splatmap::test
