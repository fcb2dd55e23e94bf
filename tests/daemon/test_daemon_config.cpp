#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "service/config/daemon_config_file.hpp"
#include "tests/support/generated_file.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;
using Value = std::variant<int, uint32_t, int64_t, uint64_t, bool, float, double, std::string,
                           std::optional<double>, OnSourceEnd, CompactionMethod, MergeCovariance,
                           raster::TileKernel, raster::Blend>;
using Fields = std::vector<std::pair<std::string, Value>>;

const fs::path kSourceRoot = (fs::path(SPLATMAP_TEST_SOURCE_DIR) / "..").lexically_normal();

Fields fields_of(const DaemonConfig& c) {
  Fields out;
  visit_daemon_config_fields(c, [&out](std::string_view name, const auto& field, const char*) {
    out.emplace_back(std::string(name), Value(field));
  });
  return out;
}

std::string value_string(const Value& v) {
  return std::visit([](const auto& x) { return config_value_text(x); }, v);
}

void expect_same_fields(const DaemonConfig& expected, const DaemonConfig& actual) {
  const Fields e = fields_of(expected), a = fields_of(actual);
  ASSERT_EQ(e.size(), a.size());
  for (size_t i = 0; i < e.size(); ++i) {
    EXPECT_TRUE(e[i].second == a[i].second)
        << e[i].first << ": expected " << value_string(e[i].second) << ", got "
        << value_string(a[i].second);
  }
}

DaemonConfig parse_ok(const std::string& text, const DaemonConfig& base = {}) {
  Result<DaemonConfig> r = parse_daemon_config(text, base);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().to_string()) << "\n--- text:\n" << text;
  return r.ok() ? *r : DaemonConfig{};
}

Error parse_error(const std::string& text) {
  Result<DaemonConfig> r = parse_daemon_config(text);
  EXPECT_FALSE(r.ok()) << "parsed:\n" << text;
  return r.ok() ? Error{} : r.error();
}

TEST(DaemonConfigFile, DaemonDefaultsAreLiveLikeAndValid) {
  const DaemonConfig c;
  EXPECT_TRUE(c.source.pacing.real_time);
  EXPECT_EQ(c.source.pacing.speed, 1.0);
  EXPECT_TRUE(c.runner.drop_frames);
  EXPECT_EQ(c.on_source_end, OnSourceEnd::kExit);
  const Status s = c.validate();
  EXPECT_FALSE(s) << s->detail;
}

TEST(DaemonConfigFile, DefaultsRoundTrip) {
  const std::string text = format_daemon_config(DaemonConfig{});
  expect_same_fields(DaemonConfig{}, parse_ok(text));
  EXPECT_NE(text.find("\nsource:\n  spec: \"synthetic\""), std::string::npos) << text;
  EXPECT_NE(text.find("\non_source_end: exit"), std::string::npos) << text;
  EXPECT_NE(text.find("\npipeline:\n  processing:\n    width: 320"), std::string::npos) << text;
  EXPECT_NE(text.find("\n    coarse:\n      pyramid_levels: 3"), std::string::npos) << text;
  EXPECT_NE(text.find("\nbus:\n  dds:\n    enabled: true"), std::string::npos) << text;
  EXPECT_NE(text.find("\n  lcm:\n    enabled: true"), std::string::npos) << text;
  EXPECT_NE(text.find("    depth_factor: null"), std::string::npos) << text;
  EXPECT_NE(text.find("# trace, debug, info, warn, error\n"), std::string::npos) << text;
}

/// Non-default candidates for a field, in order of preference.
template <class T>
std::vector<T> candidates(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return {!v};
  } else if constexpr (std::is_same_v<T, std::string>) {  // awkward characters first
    return {"a \"quoted\" \\ value\twith # and: colon",
            v + "_2",
            "debug",
            "console",
            "memq://",
            "tum:/data/a \"quoted\" # path",
            "yuyv",
            "retry",
            "500,500,320,240",
            "0.1,0,0,0,0,0,1",
            "onnx:/models/a \"quoted\" # seg.onnx",
            "hog"};
  } else if constexpr (std::is_same_v<T, std::optional<double>>) {
    return {v ? std::optional<double>() : std::optional<double>(1.0 / 3.0)};
  } else if constexpr (std::is_enum_v<T>) {
    std::vector<T> all;
    for (const auto& [value, name] : config_enum_names(T{})) all.push_back(value);
    return all;
  } else if constexpr (std::is_integral_v<T>) {
    return {static_cast<T>(v + 1), static_cast<T>(v - 1), static_cast<T>(v + 2)};
  } else {  // awkward decimals on purpose: the printed text must read back exactly
    const T third = T(1) / T(3);
    return {v * T(0.9) + T(0.0123), v * T(1.1) + T(0.0123), v * T(0.9), v * T(1.1), third};
  }
}

TEST(DaemonConfigFile, EveryFieldRoundTripsAtANonDefaultValue) {
  const size_t count = fields_of(DaemonConfig{}).size();
  ASSERT_GT(count, 100u);
  for (size_t i = 0; i < count; ++i) {
    DaemonConfig c;
    std::string name;
    bool changed = false;
    size_t k = 0;
    visit_daemon_config_fields(c, [&](std::string_view n, auto& field, const char*) {
      if (k++ != i) return;
      name = n;
      const auto original = field;
      for (const auto& candidate : candidates(original)) {
        field = candidate;
        if (field != original && !c.validate()) return void(changed = true);
      }
      field = original;
    });
    ASSERT_TRUE(changed) << name << ": no non-default candidate value validates";
    SCOPED_TRACE(name);
    expect_same_fields(c, parse_ok(format_daemon_config(c)));
  }
}

TEST(DaemonConfigFile, OverridesKeepTheBase) {
  DaemonConfig base;
  base.logging.level = "debug";
  base.source.tum.depth_factor = 1000.0;
  const DaemonConfig c = parse_ok(
      "source:\n  spec: tum:/data/fr1_desk\n  pacing:\n    real_time: false\n"
      "on_source_end: loop\nrunner:\n  max_frames: 9000000000\n"
      "pipeline:\n  tracking:\n    coarse:\n      pyramid_levels: 2\n  mapping_threads: 3\n"
      "bus:\n  dds:\n    enabled: false\n    tf_topic: ''\n  lcm:\n    url: 'memq://'\n"
      "snapshots:\n",
      base);
  DaemonConfig expected = base;
  expected.source.spec = "tum:/data/fr1_desk";
  expected.source.pacing.real_time = false;
  expected.on_source_end = OnSourceEnd::kLoop;
  expected.runner.max_frames = 9000000000;
  expected.pipeline.tracking.coarse.pyramid_levels = 2;
  expected.pipeline.mapping_threads = 3;
  expected.dds.enabled = false;
  expected.dds.tf_topic = "";
  expected.lcm.url = "memq://";
  expect_same_fields(expected, c);
  expect_same_fields(base, parse_ok("", base));
}

TEST(DaemonConfigFile, OptionalDepthFactor) {
  DaemonConfig base;
  base.source.tum.depth_factor = 1000.0;
  EXPECT_EQ(parse_ok("source:\n  tum:\n    depth_factor: 5000\n").source.tum.depth_factor, 5000.0);
  EXPECT_EQ(parse_ok("source:\n  tum:\n    intrinsics: fr1\n", base).source.tum.depth_factor,
            1000.0);  // absent: kept
  EXPECT_FALSE(parse_ok("source:\n  tum:\n    depth_factor: null\n", base).source.tum.depth_factor);
  EXPECT_FALSE(parse_ok("source:\n  tum:\n    depth_factor:\n", base).source.tum.depth_factor);
  EXPECT_EQ(parse_error("source:\n  tum:\n    depth_factor: fast\n").detail,
            "source.tum.depth_factor: expected a number or null, got 'fast'");
}

TEST(DaemonConfigFile, BadValuesNameTheirField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"source:\n  spec: ''\n", "source.spec"},
      {"source:\n  pacing:\n    speed: 0\n", "source.pacing.speed"},
      {"source:\n  tum:\n    max_dt_s: -1\n", "source.tum.max_dt_s"},
      {"source:\n  tum:\n    depth_factor: 0\n", "source.tum.depth_factor"},
      {"source:\n  replica:\n    rate_hz: 0\n", "source.replica.rate_hz"},
      {"source:\n  synthetic:\n    num_frames: 0\n", "source.synthetic.num_frames"},
      {"runner:\n  frame_queue: 0\n", "runner.frame_queue"},
      {"runner:\n  keyframe_queue: 0\n", "runner.keyframe_queue"},
      {"runner:\n  max_frames: -2\n", "runner.max_frames"},
      {"pipeline:\n  tracking:\n    coarse:\n      pyramid_levels: 0\n",
       "pipeline.tracking.coarse.pyramid_levels"},
      {"pipeline:\n  tracking_threads: 0\n", "pipeline.tracking_threads"},
      {"bus:\n  dds:\n    pose_history: 0\n", "bus.dds.pose_history"},
      {"bus:\n  dds:\n    snapshot_chunk_gaussians: 0\n", "bus.dds.snapshot_chunk_gaussians"},
      {"bus:\n  dds:\n    mask_wait_ms: -1\n", "bus.dds.mask_wait_ms"},
      {"pipeline:\n  masking:\n    semantic: bus\nbus:\n  dds:\n    enabled: false\n",
       "pipeline.masking.semantic"},
      {"bus:\n  lcm:\n    url: ''\n", "bus.lcm.url"},
      {"bus:\n  lcm:\n    map_chunk_gaussians: 0\n", "bus.lcm.map_chunk_gaussians"},
      {"snapshots:\n  state_dir: ''\n", "snapshots.state_dir"},
      {"snapshots:\n  period_s: .nan\n", "snapshots.period_s"},
      {"snapshots:\n  keep: 0\n", "snapshots.keep"},
      {"publish:\n  pose_queue: 0\n", "publish.pose_queue"},
      {"publish:\n  map_period_s: 0\n", "publish.map_period_s"},
      {"publish:\n  stall_timeout_s: .inf\n", "publish.stall_timeout_s"},
      {"logging:\n  level: verbose\n", "logging.level"},
      {"logging:\n  sink: syslog\n", "logging.sink"},
      {"logging:\n  status_period_s: -1\n", "logging.status_period_s"},
      {"logging:\n  status_period_s: 1.0e-6\n", "logging.status_period_s"},  // would spin
      {"logging:\n  status_period_s: 1.0e17\n", "logging.status_period_s"},  // overflows ms
      {"snapshots:\n  period_s: 1.0e-9\n", "snapshots.period_s"},
      {"snapshots:\n  period_s: .inf\n", "snapshots.period_s"},
      {"source:\n  spec: webcam:0\n", "source.spec"},
  };
  for (const auto& [text, field] : cases) {
    const Error e = parse_error(text);
    EXPECT_EQ(e.code, ErrorCode::kInvalidArgument) << text;
    EXPECT_EQ(e.detail.rfind(field + " ", 0), 0u)
        << "expected the message to start with " << field << ", got: " << e.detail;
  }
  DaemonConfig camera_from_cli;  // source.tum.camera is not in the file, but is still checked
  camera_from_cli.source.tum.camera = PinholeCamera{};
  camera_from_cli.source.tum.camera->width = 0;
  const Status camera = camera_from_cli.validate();
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->detail.rfind("source.tum.camera.width", 0), 0u) << camera->detail;
  EXPECT_EQ(parse_error("snapshots:\n  keep: 0\n").detail, "snapshots.keep must be >= 1, got 0");
  EXPECT_EQ(parse_error("logging:\n  level: verbose\n").detail,
            "logging.level must be one of trace, debug, info, warn, error, got \"verbose\"");
  EXPECT_EQ(parse_error("publish:\n  map_period_s: 0\n").detail,
            "publish.map_period_s must be in [0.01, 86400.0] seconds, got 0.0");
}

TEST(DaemonConfigFile, BadEnumTypeAndKeysAreNamed) {
  Error e = parse_error("on_source_end: stop\n");
  EXPECT_EQ(e.code, ErrorCode::kParseError);
  EXPECT_EQ(e.detail, "on_source_end: expected exit, idle or loop, got 'stop'");
  EXPECT_EQ(parse_ok("on_source_end: 'idle'\n").on_source_end, OnSourceEnd::kIdle);
  EXPECT_EQ(parse_error("publish:\n  pose_queue: many\n").detail,
            "publish.pose_queue: expected an integer, got 'many'");
  EXPECT_EQ(parse_error("bus:\n  dds:\n    domain_id: -1\n").detail,
            "bus.dds.domain_id: expected a non-negative integer, got '-1'");
  EXPECT_EQ(parse_error("source:\n  synthetic:\n    seed: 18446744073709551616\n").detail,
            "source.synthetic.seed: '18446744073709551616' is out of range");
  EXPECT_EQ(parse_error("runner:\n  max_frames: 9223372036854775808\n").detail,
            "runner.max_frames: '9223372036854775808' is out of range");
  EXPECT_EQ(parse_error("logging:\n  level: [info]\n").detail,
            "logging.level: expected a string, got a list");
  EXPECT_EQ(parse_error("runner:\n  async_mapping: 'true'\n").detail,
            "runner.async_mapping: expected true or false, got the quoted string 'true'");
  e = parse_error("bus:\n  dds:\n    pose_topik: x\n");
  EXPECT_EQ(e.code, ErrorCode::kParseError);
  EXPECT_EQ(e.detail, "unknown key bus.dds.pose_topik");
  EXPECT_EQ(parse_error("bus:\n  ros: {}\n").detail, "unknown key bus.ros");
  EXPECT_EQ(parse_error("tracking:\n  budget_ms: 1\n").detail, "unknown key tracking");
  EXPECT_EQ(parse_error("source:\n  tum:\n    path: /data\n")
                .detail.rfind("unknown key source.tum.path (not read from the file: set by the", 0),
            0u);
  EXPECT_EQ(parse_error("pipeline:\n  raster:\n    num_threads: 2\n").detail,
            "unknown key pipeline.raster.num_threads");
  EXPECT_EQ(parse_error("logging:\n  level: info\n  level: debug\n").detail,
            "duplicate key logging.level");
  EXPECT_EQ(parse_error("bus:\n  dds: {}\nbus:\n  lcm: {}\n").detail, "duplicate key bus");
  EXPECT_EQ(parse_error("bus: [dds]\n").detail, "bus: expected a map of keys, got a list");
  const std::string syntax = parse_error("source:\n  spec: [1\n").detail;
  EXPECT_EQ(syntax.rfind("YAML syntax error at line ", 0), 0u) << syntax;
}

TEST(DaemonConfigFile, DeployFileIsTheDefaults) {
  const fs::path path = kSourceRoot / "deploy/config/splatmapd.yaml";
  test::expect_generated_file(path, format_daemon_config(DaemonConfig{}), "splatmapd.yaml.expected",
                              "format_daemon_config(DaemonConfig{})");
  Result<DaemonConfig> loaded = load_daemon_config_file(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  expect_same_fields(DaemonConfig{}, *loaded);
}

TEST(DaemonConfigFile, LoadErrorsNameThePath) {
  const fs::path dir =
      fs::temp_directory_path() / ("splatmap_test_daemon_config_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Result<DaemonConfig> r = load_daemon_config_file(dir / "absent.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kMissingFile);
  EXPECT_NE(r.error().detail.find((dir / "absent.yaml").string()), std::string::npos);
  std::ofstream(dir / "bad.yaml") << "snapshots:\n  keep: 0\n";
  r = load_daemon_config_file(dir / "bad.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().detail, (dir / "bad.yaml").string() + ": snapshots.keep must be >= 1, got 0");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace splatmap
