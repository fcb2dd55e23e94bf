// splatmapd's command line and start-up: config errors name the field and exit 78, sources that
// cannot open and buses that cannot start fail clearly (or run without the bus).

#include <gtest/gtest.h>

#include "tests/splatmapd/daemon_fixture.hpp"

namespace splatmap::test {
namespace {

class DaemonCli : public DaemonTest {};

TEST_F(DaemonCli, VersionAndDefaultConfig) {
  EXPECT_EQ(run_daemon({"--version"}), 0);
  EXPECT_NE(log_text().find("splatmapd 0."), std::string::npos) << log_text();
  EXPECT_EQ(run_daemon({"--check-config"}), 0) << log_text();
  EXPECT_EQ(run_daemon({"--check-config", "--config",
                        SPLATMAP_TEST_SOURCE_DIR "/../deploy/config/splatmapd.yaml"}),
            0)
      << log_text();
}

TEST_F(DaemonCli, ExampleConfigsValidate) {
  for (const char* name :
       {"synthetic-demo.yaml", "tum-replay.yaml", "robot-camera.yaml", "low-power.yaml"}) {
    const std::string path = std::string(SPLATMAP_TEST_SOURCE_DIR "/../deploy/config/") + name;
    EXPECT_EQ(run_daemon({"--check-config", "--config", path}), 0) << name << ": " << log_text();
  }
}

TEST_F(DaemonCli, PrintedConfigReadsBackUnchanged) {
  Settings s = base_settings();
  s["bus.dds.pose_history"] = "7";
  const auto config = write_config(s);
  ASSERT_EQ(run_daemon({"--print-config", "--config", config.string()}), 0) << log_text();
  const std::string printed = log_text();
  std::ofstream(dir_ / "printed.yaml") << printed;
  ASSERT_EQ(run_daemon({"--print-config", "--config", (dir_ / "printed.yaml").string()}), 0);
  EXPECT_EQ(log_text(), printed);
  EXPECT_NE(printed.find("pose_history: 7"), std::string::npos);
}

TEST_F(DaemonCli, BadValuesExit78NamingTheField) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"pipeline.mapping.window_size", "0"},
      {"bus.dds.pose_history", "0"},
      {"bus.lcm.map_chunk_gaussians", "0"},
      {"snapshots.keep", "0"},
      {"logging.level", "loud"},
      {"on_source_end", "sometimes"},
      {"runner.frame_queue", "0"},
      {"publish.map_period_s", "-1"},
      {"source.pacing.speed", "0"},
  };
  for (const auto& [key, value] : bad) {
    Settings s = base_settings();
    s[key] = value;
    const auto config = write_config(s);
    EXPECT_EQ(run_daemon({"--config", config.string()}), 78) << key;
    const std::string field = key.substr(key.rfind('.') + 1);
    EXPECT_NE(log_text().find(field), std::string::npos) << key << ": " << log_text();
  }
  Settings unknown = base_settings();
  unknown["bus.dds.colour"] = "red";
  EXPECT_EQ(run_daemon({"--config", write_config(unknown).string()}), 78);
  EXPECT_NE(log_text().find("bus.dds.colour"), std::string::npos) << log_text();
  EXPECT_EQ(run_daemon({"--config", (dir_ / "missing.yaml").string()}), 78);
  EXPECT_NE(log_text().find("missing.yaml"), std::string::npos) << log_text();
}

TEST_F(DaemonCli, UnknownSourceIsAConfigError) {
  const auto config = write_config(base_settings());
  EXPECT_EQ(run_daemon({"--config", config.string(), "--source", "webcam:0"}), 78);
  EXPECT_NE(log_text().find("source.spec must be synthetic, tum:PATH"), std::string::npos)
      << log_text();
  EXPECT_EQ(run_daemon({"--check-config", "--config", config.string(), "--source", "webcam:0"}),
            78);
}

TEST_F(DaemonCli, UnreadableDatasetFailsNamingThePath) {
  const auto config = write_config(base_settings());
  const std::string missing = (dir_ / "no_such_dataset").string();
  EXPECT_EQ(run_daemon({"--config", config.string(), "--source", "tum:" + missing}), 1);
  EXPECT_NE(log_text().find(missing), std::string::npos) << log_text();
}

TEST_F(DaemonCli, RequiredBusThatCannotStartStopsTheDaemon) {
  // DDS: a Cyclone config naming an interface this machine does not have.
  std::ofstream(dir_ / "bad_cyclone.xml")
      << "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><General>"
         "<Interfaces><NetworkInterface name=\"nonexistent9\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General></Domain></CycloneDDS>";
  const std::string bad_uri = "CYCLONEDDS_URI=file://" + (dir_ / "bad_cyclone.xml").string();
  Settings s = base_settings();
  s["bus.dds.required"] = "true";
  EXPECT_EQ(run_daemon({"--config", write_config(s).string()}, {bad_uri}), 1);
  EXPECT_NE(log_text().find("dds: cannot start"), std::string::npos) << log_text();
  s["bus.dds.required"] = "false";  // optional: runs without it, to the end of the source
  EXPECT_EQ(run_daemon({"--config", write_config(s).string()}, {bad_uri}), 0) << log_text();
  EXPECT_NE(log_text().find("running without it"), std::string::npos) << log_text();
  // LCM: a log in a folder that does not exist.
  Settings l = base_settings();
  l["bus.lcm.url"] = "'file://" + (dir_ / "no_such_dir" / "x.lcmlog").string() + "?mode=w'";
  l["bus.lcm.required"] = "true";
  EXPECT_EQ(run_daemon({"--config", write_config(l).string()}), 1);
  EXPECT_NE(log_text().find("lcm: cannot start"), std::string::npos) << log_text();
}

TEST_F(DaemonCli, RunsWithNeitherBus) {
  Settings s = base_settings();
  s["bus.dds.enabled"] = "false";
  s["bus.lcm.enabled"] = "false";
  EXPECT_EQ(run_daemon({"--config", write_config(s).string()}), 0) << log_text();
  EXPECT_TRUE(std::filesystem::exists(state_dir() / "snapshots" / "latest")) << log_text();
}

// A camera that is not there: with on_absent exit the daemon stops at once naming the device;
// with retry it keeps running (reconnecting, shown on the status channel) until stopped.
TEST_F(DaemonCli, AbsentCameraExitsOrRetriesAsConfigured) {
  const std::string color = (dir_ / "video_missing0").string();
  const std::string depth = (dir_ / "video_missing1").string();
  Settings s = base_settings();
  s["source.spec"] = "'v4l2:" + color + "," + depth + "'";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(run_daemon({"--config", write_config(s).string()}, {}, std::chrono::seconds(30)), 1);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
  EXPECT_NE(log_text().find(color), std::string::npos) << log_text();

  s["source.camera.on_absent"] = "retry";
  s["source.camera.reconnect_initial_s"] = "0.1";
  s["source.camera.reconnect_max_s"] = "0.2";
  auto daemon = start_daemon({"--config", write_config(s).string()});
  ASSERT_TRUE(eventually([&] { return log_text().find("reconnecting") != std::string::npos; },
                         std::chrono::seconds(30)))
      << log_text();
  EXPECT_TRUE(daemon->running());
  daemon->signal(SIGTERM);
  const auto code = daemon->wait_for(std::chrono::seconds(30));
  ASSERT_TRUE(code) << log_text();
  EXPECT_EQ(*code, 0) << log_text();
}

}  // namespace
}  // namespace splatmap::test
