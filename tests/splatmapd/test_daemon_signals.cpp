// splatmapd under systemd's protocols and signals: READY/RELOADING/STOPPING on a fake notify
// socket, SIGTERM mid-run leaves a complete snapshot, SIGHUP reloads (and survives a bad file),
// the watchdog is fed only while frames arrive, and --resume continues from the snapshot.

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>

#include "core/trajectory/trajectory.hpp"
#include "service/io/map_file.hpp"
#include "tests/splatmapd/daemon_fixture.hpp"
#include "tests/splatmapd/notify_socket.hpp"

namespace splatmap::test {
namespace {

using namespace std::chrono_literals;

class DaemonSignals : public DaemonTest {};

TEST_F(DaemonSignals, SigtermMidRunLeavesACompleteSnapshot) {
  Settings s = base_settings();
  s["source.synthetic.num_frames"] = "600";  // 20 s at real time: SIGTERM comes long before
  s["source.pacing.real_time"] = "true";
  s["snapshots.period_s"] = "100";  // only the shutdown snapshot
  NotifySocket notify(dir_ / "notify.sock");
  auto daemon = start_daemon({"--config", write_config(s).string()}, {notify.env()});
  ASSERT_TRUE(eventually([&] { return log_text().find("frame 2") != std::string::npos; }, 60s))
      << log_text();
  ASSERT_TRUE(eventually([&] { return !notify.matching("READY=1").empty(); }, 5s));
  daemon->signal(SIGTERM);
  const auto code = daemon->wait_for(60s);
  ASSERT_TRUE(code) << "did not stop after SIGTERM\n" << log_text();
  EXPECT_EQ(*code, 0) << log_text();
  EXPECT_FALSE(notify.matching("STOPPING=1").empty());
  const nlohmann::json manifest = latest_manifest();
  EXPECT_LT(manifest["frame_index"].get<int64_t>(), 599) << "the source ran to its end";
  const auto map = read_ply_file(latest_dir() / "map.ply");
  ASSERT_TRUE(map) << map.error().to_string();
  EXPECT_EQ(static_cast<int64_t>(map->size()), manifest["map_size"].get<int64_t>());
  EXPECT_GT(map->size(), 0u);
}

TEST_F(DaemonSignals, SighupReloadsAndSurvivesABadFile) {
  Settings s = base_settings();
  s["on_source_end"] = "idle";
  const auto config = write_config(s);
  NotifySocket notify(dir_ / "notify.sock");
  auto daemon = start_daemon({"--config", config.string()}, {notify.env()});
  ASSERT_TRUE(
      eventually([&] { return log_text().find("serving the last map") != std::string::npos; }, 60s))
      << log_text();
  s["logging.level"] = "debug";
  s["snapshots.keep"] = "5";
  s["pipeline.mapping.window_size"] = "4";  // not reloadable: reported
  write_config(s);
  daemon->signal(SIGHUP);
  ASSERT_TRUE(
      eventually([&] { return log_text().find("SIGHUP: reloaded") != std::string::npos; }, 10s))
      << log_text();
  EXPECT_NE(log_text().find("need a restart"), std::string::npos) << log_text();
  std::ofstream(config) << "logging:\n  level: [not, a, level]\n";
  daemon->signal(SIGHUP);
  ASSERT_TRUE(
      eventually([&] { return log_text().find("reload failed") != std::string::npos; }, 10s))
      << log_text();
  EXPECT_TRUE(daemon->running());
  daemon->signal(SIGTERM);
  const auto code = daemon->wait_for(30s);
  ASSERT_TRUE(code) << log_text();
  EXPECT_EQ(*code, 0) << log_text();
  // systemd's sequence: READY, then RELOADING + READY per SIGHUP, then STOPPING.
  std::vector<std::string> kinds;
  for (const auto& m : notify.messages()) {
    for (const char* k : {"READY=1", "RELOADING=1", "STOPPING=1"}) {
      if (m.text.find(k) != std::string::npos) kinds.push_back(k);
    }
  }
  const std::vector<std::string> expected = {"READY=1",     "RELOADING=1", "READY=1",
                                             "RELOADING=1", "READY=1",     "STOPPING=1"};
  EXPECT_EQ(kinds, expected);
  EXPECT_FALSE(notify.matching("STATUS=").empty());
  // The final refinement before idling, as `systemctl status` shows it.
  EXPECT_FALSE(notify.matching("source refining").empty());
}

// Frames 1.5 s apart with a 0.5 s stall timeout: the watchdog (every 1/3 of 0.3 s) is fed
// right after each frame and not in the gaps between them.
TEST_F(DaemonSignals, WatchdogIsFedOnlyWhileFramesArrive) {
  Settings s = base_settings();
  s["source.synthetic.num_frames"] = "4";
  s["source.pacing.real_time"] = "true";
  s["source.pacing.speed"] = "0.022";  // 30 Hz stamps played about 1.5 s apart
  s["publish.stall_timeout_s"] = "0.5";
  NotifySocket notify(dir_ / "notify.sock");
  const int code = run_daemon({"--config", write_config(s).string()},
                              {notify.env(), "WATCHDOG_USEC=300000", "WATCHDOG_PID=$PID"});
  EXPECT_EQ(code, 0) << log_text();
  const auto feeds = notify.matching("WATCHDOG=1");
  ASSERT_GE(feeds.size(), 2u) << log_text();
  double longest_gap_s = 0.0;
  for (size_t i = 1; i < feeds.size(); ++i) {
    longest_gap_s =
        std::max(longest_gap_s, std::chrono::duration<double>(feeds[i].t - feeds[i - 1].t).count());
  }
  EXPECT_GT(longest_gap_s, 0.8) << "fed while stalled";
  EXPECT_NE(log_text().find("not feeding the systemd watchdog"), std::string::npos) << log_text();

  // The same at full speed (default stall timeout): fed throughout, never reported stalled.
  s["source.pacing.speed"] = "1.0";
  s["source.synthetic.num_frames"] = "60";
  s.erase("publish.stall_timeout_s");
  NotifySocket steady(dir_ / "notify2.sock");
  EXPECT_EQ(run_daemon({"--config", write_config(s).string()},
                       {steady.env(), "WATCHDOG_USEC=300000", "WATCHDOG_PID=$PID"}),
            0);
  EXPECT_GE(steady.matching("WATCHDOG=1").size(), 3u);
  EXPECT_EQ(log_text().find("not feeding the systemd watchdog"), std::string::npos) << log_text();
}

// A source that waits a long time for its next frame (here 33 s between frames) must not delay
// the stop: SIGTERM interrupts the wait, and the final snapshot is written.
TEST_F(DaemonSignals, SigtermDuringALongWaitForAFrameStopsPromptly) {
  Settings s = base_settings();
  s["source.pacing.real_time"] = "true";
  s["source.pacing.speed"] = "0.001";
  auto daemon = start_daemon({"--config", write_config(s).string()});
  ASSERT_TRUE(
      eventually([&] { return log_text().find("status: frame 0 ") != std::string::npos; }, 60s))
      << log_text();
  daemon->signal(SIGTERM);
  const auto code = daemon->wait_for(20s);
  ASSERT_TRUE(code) << "still waiting for the next frame after SIGTERM\n" << log_text();
  EXPECT_EQ(*code, 0) << log_text();
  EXPECT_EQ(latest_manifest()["frame_index"].get<int64_t>(), 0);
}

// The final refinement once the source ends, made endless here (no time limit, a huge count):
// SIGTERM ends it within a step, and the refined map is what is saved.
TEST_F(DaemonSignals, SigtermDuringTheFinalRefinementStopsPromptly) {
  Settings s = base_settings();
  s["pipeline.mapping.final_refine_per_keyframe"] = "100000";
  s["pipeline.mapping.final_refine_budget_ms"] = "0";
  auto daemon = start_daemon({"--config", write_config(s).string()});
  ASSERT_TRUE(eventually(
      [&] { return log_text().find("source ended: refining the map") != std::string::npos; }, 60s))
      << log_text();
  std::this_thread::sleep_for(500ms);
  daemon->signal(SIGTERM);
  const auto code = daemon->wait_for(20s);
  ASSERT_TRUE(code) << "still refining after SIGTERM\n" << log_text();
  EXPECT_EQ(*code, 0) << log_text();
  const std::string log = log_text();
  const size_t done = log.find("final refinement: ");
  ASSERT_NE(done, std::string::npos) << log;
  EXPECT_GT(std::stoi(log.substr(done + 18)), 0) << log.substr(done, 80);
  const nlohmann::json manifest = latest_manifest();
  EXPECT_EQ(manifest["frame_index"].get<int64_t>(), 39);
  const auto map = read_ply_file(latest_dir() / "map.ply");
  ASSERT_TRUE(map) << map.error().to_string();
  EXPECT_EQ(static_cast<int64_t>(map->size()), manifest["map_size"].get<int64_t>());
}

TEST_F(DaemonSignals, ResumeContinuesFromTheLatestSnapshot) {
  Settings s = base_settings();
  s["runner.max_frames"] = "20";
  ASSERT_EQ(run_daemon({"--config", write_config(s).string()}), 0) << log_text();
  const nlohmann::json first = latest_manifest();
  ASSERT_EQ(first["frame_index"].get<int64_t>(), 19);
  s.erase("runner.max_frames");
  s["source.synthetic.first_frame"] = "20";
  ASSERT_EQ(run_daemon({"--config", write_config(s).string(), "--resume"}), 0) << log_text();
  EXPECT_NE(log_text().find("resuming from"), std::string::npos) << log_text();
  const nlohmann::json second = latest_manifest();
  EXPECT_GT(second["sequence"].get<int64_t>(), first["sequence"].get<int64_t>());
  const auto resumed = parse_tum_trajectory(read_text(latest_dir() / "trajectory.txt"));
  ASSERT_TRUE(resumed) << resumed.error().to_string();
  ASSERT_EQ(resumed->size(), 40u) << "the resumed trajectory continues the saved one";

  Settings whole = base_settings();  // the reference: frames 0..39 in one run
  whole["snapshots.state_dir"] = "'" + (dir_ / "whole").string() + "'";
  ASSERT_EQ(run_daemon({"--config", write_config(whole).string()}), 0) << log_text();
  const auto reference =
      parse_tum_trajectory(read_text(latest_snapshot(dir_ / "whole") / "trajectory.txt"));
  ASSERT_TRUE(reference && reference->size() == 40u);
  for (size_t i = 20; i < 40; ++i) {
    const double dt =
        ((*resumed)[i].T_w_c.translation() - (*reference)[i].T_w_c.translation()).norm();
    EXPECT_LT(dt, 0.02) << "frame " << i << " is " << dt << " m from the uninterrupted run";
  }
  // Not re-initialised: frame 20 starts near frame 19, not at the identity.
  EXPECT_LT(((*resumed)[20].T_w_c.translation() - (*resumed)[19].T_w_c.translation()).norm(), 0.03);
  EXPECT_GT((*resumed)[20].T_w_c.translation().norm(), 0.05);
}

// Killed (SIGKILL: no shutdown snapshot) while snapshots are written every 0.1 s: whatever
// moment the kill hits, "latest" names a complete snapshot and --resume starts from it.
TEST_F(DaemonSignals, KilledMidRunLeavesALoadableLatestSnapshot) {
  Settings s = base_settings();
  s["source.synthetic.num_frames"] = "600";
  s["source.pacing.real_time"] = "true";
  s["snapshots.period_s"] = "0.1";
  s["snapshots.keep"] = "2";
  const auto config = write_config(s);
  auto daemon = start_daemon({"--config", config.string()});
  ASSERT_TRUE(eventually([&] { return log_text().find("snap-000005") != std::string::npos; }, 60s))
      << log_text();
  daemon->signal(SIGKILL);
  ASSERT_TRUE(daemon->wait_for(10s));
  const nlohmann::json manifest = latest_manifest();
  const auto map = read_ply_file(latest_dir() / "map.ply");
  ASSERT_TRUE(map) << map.error().to_string();
  EXPECT_EQ(static_cast<int64_t>(map->size()), manifest["map_size"].get<int64_t>());
  s["source.synthetic.num_frames"] = "30";
  s["source.pacing.real_time"] = "false";
  ASSERT_EQ(run_daemon({"--config", write_config(s).string(), "--resume"}, {}, 120s), 0)
      << log_text();
  EXPECT_NE(log_text().find("resuming from"), std::string::npos) << log_text();
}

// Tracking goes on while the map stays the same (here: no keyframe after the first, as when
// mapping is starved): snapshots still follow the poses, so a kill loses at most one period.
TEST_F(DaemonSignals, NewPosesAreSnapshottedWhileTheMapStaysTheSame) {
  Settings s = base_settings();
  s["source.synthetic.num_frames"] = "600";
  s["source.pacing.real_time"] = "true";
  s["snapshots.period_s"] = "0.2";
  s["snapshots.keep"] = "20";
  s["pipeline.keyframes.max_translation_m"] = "100.0";
  s["pipeline.keyframes.max_rotation_deg"] = "180.0";
  s["pipeline.keyframes.min_overlap"] = "0.0";
  s["pipeline.keyframes.urgent_overlap"] = "0.0";
  s["pipeline.keyframes.max_interval"] = "100000";
  auto daemon = start_daemon({"--config", write_config(s).string()});
  ASSERT_TRUE(eventually([&] { return log_text().find("snap-000006") != std::string::npos; }, 60s))
      << log_text();
  daemon->signal(SIGKILL);
  ASSERT_TRUE(daemon->wait_for(10s));
  // The complete snapshots (not an interrupted .tmp one), oldest first: more snapshots than map
  // versions (some hold the same map with more poses), poses never going back.
  std::vector<nlohmann::json> kept;
  for (const auto& e : std::filesystem::directory_iterator(state_dir() / "snapshots")) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("snap-") && !name.ends_with(".tmp")) {
      kept.push_back(nlohmann::json::parse(read_text(e.path() / "manifest.json")));
    }
  }
  ASSERT_GE(kept.size(), 6u);
  std::sort(kept.begin(), kept.end(),
            [](const auto& a, const auto& b) { return a["sequence"] < b["sequence"]; });
  std::set<int64_t> versions;
  for (size_t k = 0; k < kept.size(); ++k) {
    versions.insert(kept[k]["map_version"].get<int64_t>());
    if (k > 0) {
      EXPECT_LE(kept[k - 1]["frame_index"], kept[k]["frame_index"]);
    }
  }
  EXPECT_LT(versions.size(), kept.size()) << "a snapshot only when the map changed";
}

// on_source_end loop: the source is replayed (with a fresh map per pass) until SIGTERM; map
// versions keep increasing across passes.
TEST_F(DaemonSignals, LoopReplaysTheSourceUntilStopped) {
  Settings s = base_settings();
  s["source.synthetic.num_frames"] = "12";
  s["on_source_end"] = "loop";
  auto daemon = start_daemon({"--config", write_config(s).string()});
  auto passes = [&] {
    const std::string log = log_text();
    size_t n = 0;
    for (size_t at = log.find("replaying"); at != std::string::npos;
         at = log.find("replaying", at + 1)) {
      ++n;
    }
    return n;
  };
  ASSERT_TRUE(eventually([&] { return passes() >= 3; }, 120s)) << log_text();
  EXPECT_TRUE(daemon->running());
  daemon->signal(SIGTERM);
  const auto code = daemon->wait_for(60s);
  ASSERT_TRUE(code) << log_text();
  EXPECT_EQ(*code, 0) << log_text();
  const nlohmann::json manifest = latest_manifest();
  EXPECT_GT(manifest["map_version"].get<int64_t>(), 3 * 2) << "versions restarted with a pass";
}

}  // namespace
}  // namespace splatmap::test
