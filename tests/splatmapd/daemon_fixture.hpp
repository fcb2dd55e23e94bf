#pragma once
// Running the built splatmapd (SPLATMAP_DAEMON) in tests: a temp folder per test, a config
// written from dotted keys, Cyclone DDS on loopback (deploy/cyclonedds/loopback.xml), LCM to a
// file:// log in the folder (never multicast).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/support/child_process.hpp"

namespace splatmap::test {

using Settings = std::map<std::string, std::string>;  // dotted key -> YAML value

/// Nested YAML of dotted keys (sorted keys keep each section together).
inline std::string yaml_of(const Settings& settings) {
  std::string out;
  std::vector<std::string> open;  // the sections of the previous key
  for (const auto& [key, value] : settings) {
    std::vector<std::string> parts;
    for (size_t b = 0, e; b <= key.size(); b = e + 1) {
      e = key.find('.', b);
      if (e == std::string::npos) e = key.size();
      parts.push_back(key.substr(b, e - b));
    }
    size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) {
      ++common;
    }
    for (size_t i = common; i + 1 < parts.size(); ++i) {
      out += std::string(2 * i, ' ') + parts[i] + ":\n";
    }
    out += std::string(2 * (parts.size() - 1), ' ') + parts.back() + ": " + value + "\n";
    open.assign(parts.begin(), parts.end() - 1);
  }
  return out;
}

class DaemonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("splatmapd_") + info->test_suite_name() + "_" + info->name() + "_" +
            std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

  /// A short, fast, deterministic-enough run: 40 synthetic frames as fast as possible.
  Settings base_settings() const {
    return {
        {"source.spec", "synthetic"},
        {"source.synthetic.num_frames", "40"},
        {"source.pacing.real_time", "false"},
        {"runner.drop_frames", "false"},
        {"on_source_end", "exit"},
        {"pipeline.processing.width", "160"},
        {"snapshots.state_dir", "'" + state_dir().string() + "'"},
        {"snapshots.period_s", "0.5"},
        {"logging.status_period_s", "0.5"},
        {"publish.map_period_s", "0.2"},
        {"bus.lcm.url", "'file://" + lcm_log().string() + "?mode=w'"},
        {"bus.dds.domain_id", std::to_string(domain())},
    };
  }

  /// This test process's DDS domain: tests run in parallel must not hear each other's daemons
  /// (they publish on the same topics). One of 201..231 (the other bus tests use lower ids),
  /// held for the process's life by an exclusive lock on /tmp/splatmap-test-dds-domain-N.lock,
  /// so two test processes never share one (201 + pid % 32 alone let ctest -j2 pair two
  /// daemon tests on a domain: poses of one arrived at the other's probe).
  static uint32_t domain() {
    static const uint32_t held = [] {
      constexpr uint32_t kFirst = 201, kCount = 31;
      const auto start = static_cast<uint32_t>(getpid());
      for (uint32_t k = 0; k < kCount; ++k) {
        const uint32_t d = kFirst + (start + k) % kCount;
        const std::string lock = "/tmp/splatmap-test-dds-domain-" + std::to_string(d) + ".lock";
        const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open: held
        if (fd >= 0) ::close(fd);
      }
      ADD_FAILURE() << "no free DDS test domain in 201..231 (31 daemon tests at once?)";
      return kFirst + start % kCount;
    }();
    return held;
  }

  std::filesystem::path write_config(const Settings& settings, const std::string& name = "c.yaml") {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path) << yaml_of(settings);
    return path;
  }

  std::filesystem::path state_dir() const { return dir_ / "state"; }

  /// The snapshot folder that <state>/snapshots/latest names.
  static std::filesystem::path latest_snapshot(const std::filesystem::path& state) {
    const auto snaps = state / "snapshots";
    std::string name = read_text(snaps / "latest");
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    return snaps / name;
  }
  std::filesystem::path latest_dir() const { return latest_snapshot(state_dir()); }
  nlohmann::json latest_manifest() const {
    return nlohmann::json::parse(read_text(latest_dir() / "manifest.json"));
  }
  std::filesystem::path lcm_log() const { return dir_ / "bus.lcmlog"; }
  std::filesystem::path log_path(const std::string& name = "daemon.log") const {
    return dir_ / name;
  }

  static std::string cyclone_uri() {
    return "CYCLONEDDS_URI=file://" SPLATMAP_TEST_SOURCE_DIR "/../deploy/cyclonedds/loopback.xml";
  }

  /// Starts splatmapd with `args`; output to log_path(log).
  std::unique_ptr<ChildProcess> start_daemon(const std::vector<std::string>& args,
                                             std::vector<std::string> env = {},
                                             const std::string& log = "daemon.log") {
    std::vector<std::string> argv{SPLATMAP_DAEMON};
    argv.insert(argv.end(), args.begin(), args.end());
    env.insert(env.begin(), cyclone_uri());  // entries given by the test override it
    return std::make_unique<ChildProcess>(argv, env, log_path(log));
  }

  /// Runs splatmapd to the end (bounded); returns its exit code (-1 on timeout).
  int run_daemon(const std::vector<std::string>& args, std::vector<std::string> env = {},
                 std::chrono::seconds timeout = std::chrono::seconds(120)) {
    auto daemon = start_daemon(args, std::move(env));
    const auto code = daemon->wait_for(timeout);
    return code ? *code : -1;
  }

  std::string log_text(const std::string& name = "daemon.log") const {
    return read_text(log_path(name));
  }

  std::filesystem::path dir_;
};

}  // namespace splatmap::test
