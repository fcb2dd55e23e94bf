// Crash consistency (label slow): splatmapd killed with SIGKILL at 30 random (seeded) moments,
// each time restarted with --resume on a source that continues where the snapshot ends (as a
// camera would). After every kill: "latest" names a complete, loadable snapshot whose
// trajectory has every frame up to its manifest's; the snapshot is at most about one snapshot
// period old; the state directory holds no more than `keep` snapshots and one interrupted write
// (leftovers are cleaned at start). At the end the whole trajectory has no gap.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "core/trajectory/trajectory.hpp"
#include "service/io/map_file.hpp"
#include "tests/splatmapd/daemon_fixture.hpp"

namespace splatmap::test {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kKills = 30;
constexpr int kKeep = 2;
constexpr double kPeriodS = 1.0;  // snapshots.period_s
constexpr double kFrameDtS = 1.0 / 30.0;

class DaemonCrash : public DaemonTest {};

/// Seconds since the epoch of a file's last modification.
double mtime_s(const fs::path& path) {
  struct stat st {};
  EXPECT_EQ(stat(path.c_str(), &st), 0) << path;
  return static_cast<double>(st.st_mtim.tv_sec) + 1e-9 * static_cast<double>(st.st_mtim.tv_nsec);
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// Checks the snapshot that "latest" names and returns its trajectory.
Trajectory check_latest(const fs::path& latest, const nlohmann::json& manifest) {
  const auto map = read_ply_file(latest / "map.ply");
  EXPECT_TRUE(map) << latest << ": " << (map ? "" : map.error().to_string());
  if (map) {
    EXPECT_EQ(static_cast<int64_t>(map->size()), manifest["map_size"].get<int64_t>());
  }
  const auto trajectory = parse_tum_trajectory(read_text(latest / "trajectory.txt"));
  EXPECT_TRUE(trajectory) << latest;
  if (!trajectory) return {};
  EXPECT_EQ(static_cast<int64_t>(trajectory->size()), manifest["frame_index"].get<int64_t>() + 1)
      << latest << ": the trajectory misses frames";
  if (!trajectory->empty()) {
    EXPECT_NEAR(trajectory->back().t_s, manifest["t_s"].get<double>(), 1e-6) << latest;
  }
  return *trajectory;
}

/// Entries of <state>/snapshots by kind: complete snapshots, interrupted ones, other files.
struct Listing {
  int complete = 0, interrupted = 0, other = 0;
};
Listing list_state(const fs::path& snapshots) {
  Listing l;
  for (const auto& e : fs::directory_iterator(snapshots)) {
    const std::string name = e.path().filename().string();
    if (name == "latest") continue;
    if (name.ends_with(".tmp") || name.starts_with("latest.tmp.")) {
      ++l.interrupted;
    } else if (name.starts_with("snap-")) {
      ++l.complete;
    } else {
      ++l.other;
    }
  }
  return l;
}

TEST_F(DaemonCrash, ThirtyKillsEachResumeFromACompleteSnapshot) {
  Settings s = base_settings();
  s["source.synthetic.num_frames"] = "100000";  // never ends during the test
  s["snapshots.period_s"] = std::to_string(kPeriodS);
  s["snapshots.keep"] = std::to_string(kKeep);
  s["bus.dds.enabled"] = "false";  // the buses are not under test; start-up is faster without
  s["bus.lcm.enabled"] = "false";
  std::mt19937 rng(20261220);
  std::uniform_real_distribution<double> delay_s(0.5, 3.0);
  int64_t first_frame = 0, last_index = -1;
  for (int kill = 0; kill < kKills; ++kill) {
    SCOPED_TRACE("kill " + std::to_string(kill));
    s["source.synthetic.first_frame"] = std::to_string(first_frame);
    std::vector<std::string> args{"--config", write_config(s).string()};
    if (kill > 0) args.push_back("--resume");
    const std::string log = "run" + std::to_string(kill) + ".log";
    auto daemon = start_daemon(args, {}, log);
    ASSERT_TRUE(
        eventually([&] { return log_text(log).find("] ready: ") != std::string::npos; }, 60s))
        << log_text(log);
    const double ready_s = now_s();
    if (kill > 0) {
      EXPECT_NE(log_text(log).find("resuming from"), std::string::npos) << log_text(log);
    }
    // The first run must live long enough to write a snapshot.
    const double wait_s = kill == 0 ? 3.0 : delay_s(rng);
    std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
    ASSERT_TRUE(daemon->running()) << log_text(log);
    const double kill_s = now_s();
    daemon->signal(SIGKILL);
    ASSERT_TRUE(daemon->wait_for(10s));

    const fs::path latest = latest_dir();
    const nlohmann::json manifest = latest_manifest();
    check_latest(latest, manifest);
    const int64_t index = manifest["frame_index"].get<int64_t>();
    EXPECT_GE(index, last_index) << "the snapshot went backwards";
    // The run loses at most a snapshot period of its work (plus the time to write one): the
    // time it ran since the snapshot was written, or since it was ready when the snapshot is
    // the previous run's (the time between runs is not the daemon's: the camera goes on from
    // the snapshot's frame, below). Snapshots are written whenever poses were added, whether
    // or not mapping changed the map (a starved mapper must not stop them).
    const double since_s = kill_s - std::max(ready_s, mtime_s(latest / "manifest.json"));
    EXPECT_LT(since_s, kPeriodS + 1.5) << "snapshot " << latest << ": the run worked " << since_s
                                       << " s after it (or after ready) until the kill";
    const Listing l = list_state(state_dir() / "snapshots");
    EXPECT_LE(l.complete, kKeep + 1) << "snapshots accumulate";
    EXPECT_LE(l.interrupted, 1) << "interrupted writes accumulate (not cleaned at start)";
    EXPECT_EQ(l.other, 0);
    if (HasFailure()) return;
    first_frame = index + 1;  // the camera goes on from the frame after the snapshot
    last_index = index;
  }

  // A last run to a clean exit: the trajectory has every frame, evenly spaced.
  s["source.synthetic.first_frame"] = std::to_string(first_frame);
  s["source.synthetic.num_frames"] = std::to_string(first_frame + 10);
  ASSERT_EQ(run_daemon({"--config", write_config(s).string(), "--resume"}), 0) << log_text();
  const nlohmann::json manifest = latest_manifest();
  EXPECT_EQ(manifest["frame_index"].get<int64_t>(), first_frame + 9);
  const Trajectory all = check_latest(latest_dir(), manifest);
  ASSERT_EQ(static_cast<int64_t>(all.size()), first_frame + 10);
  for (size_t i = 1; i < all.size(); ++i) {
    ASSERT_NEAR(all[i].t_s - all[i - 1].t_s, kFrameDtS, 1e-4) << "gap before pose " << i;
  }
  const Listing l = list_state(state_dir() / "snapshots");
  EXPECT_EQ(l.complete, kKeep);
  EXPECT_EQ(l.interrupted, 0);
  std::printf("%d kills resumed; %lld frames in the final trajectory\n", kKills,
              static_cast<long long>(all.size()));
}

}  // namespace
}  // namespace splatmap::test
