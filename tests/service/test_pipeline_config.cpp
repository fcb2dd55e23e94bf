#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "service/config/pipeline_config_file.hpp"
#include "tests/support/config_table_scanner.hpp"
#include "tests/support/generated_file.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;
using Value =
    std::variant<int, uint32_t, int64_t, bool, float, double, std::string>;  // enums as int
using Fields = std::vector<std::pair<std::string, Value>>;

const fs::path kSourceRoot = (fs::path(SPLATMAP_TEST_SOURCE_DIR) / "..").lexically_normal();

Fields fields_of(const PipelineConfig& c) {
  Fields out;
  visit_pipeline_config_fields(c, [&out](std::string_view name, const auto& field, const char*) {
    using T = std::remove_cvref_t<decltype(field)>;
    if constexpr (std::is_enum_v<T>) {
      out.emplace_back(std::string(name), Value(static_cast<int>(field)));
    } else {
      out.emplace_back(std::string(name), Value(field));
    }
  });
  return out;
}

std::string value_string(const Value& v) {
  std::ostringstream s;
  s.precision(17);
  std::visit(
      [&s](const auto& x) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(x)>, std::string>) {
          s << x;
        } else {
          s << +x;
        }
      },
      v);
  return s.str();
}

void expect_same_fields(const PipelineConfig& expected, const PipelineConfig& actual) {
  const Fields e = fields_of(expected), a = fields_of(actual);
  ASSERT_EQ(e.size(), a.size());
  for (size_t i = 0; i < e.size(); ++i) {
    EXPECT_TRUE(e[i].second == a[i].second)
        << e[i].first << ": expected " << value_string(e[i].second) << ", got "
        << value_string(a[i].second);
  }
}

PipelineConfig parse_ok(const std::string& text, const PipelineConfig& base = {}) {
  Result<PipelineConfig> r = parse_pipeline_config(text, base);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().to_string()) << "\n--- text:\n" << text;
  return r.ok() ? *r : PipelineConfig{};
}

Error parse_error(const std::string& text) {
  Result<PipelineConfig> r = parse_pipeline_config(text);
  EXPECT_FALSE(r.ok()) << "parsed:\n" << text;
  return r.ok() ? Error{} : r.error();
}

TEST(PipelineConfigFile, DefaultsRoundTrip) {
  const std::string text = format_pipeline_config(PipelineConfig{});
  expect_same_fields(PipelineConfig{}, parse_ok(text));
  EXPECT_NE(text.find("tracking:\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\n  coarse:\n    pyramid_levels: 3"), std::string::npos) << text;
  EXPECT_NE(text.find("# levels, each half the previous size (>= 1)\n"), std::string::npos);
  EXPECT_NE(text.find("budget_ms: 70.0"), std::string::npos) << text;
}

TEST(PipelineConfigFile, ExtremeNumbersRoundTrip) {
  PipelineConfig c;
  c.tracking.budget_ms = -2.5e-300;  // <= 0: no budget
  c.mapping.budget_ms = 1.5e20;
  c.mapping.seed = 4294967295u;
  c.processing.width = 0;
  c.raster.near_m = std::numeric_limits<float>::min();
  ASSERT_FALSE(c.validate());
  const std::string text = format_pipeline_config(c);
  EXPECT_NE(text.find("budget_ms: -2.5e-300"), std::string::npos) << text;
  EXPECT_NE(text.find("budget_ms: 1.5e+20"), std::string::npos) << text;
  EXPECT_NE(text.find("seed: 4294967295"), std::string::npos) << text;
  expect_same_fields(c, parse_ok(text));
}

/// Non-default candidates for a field, in order of preference.
template <class T>
std::vector<T> candidates(T v) {
  if constexpr (std::is_same_v<T, bool>) {
    return {!v};
  } else if constexpr (std::is_same_v<T, std::string>) {  // masking.semantic
    return {"onnx:/models/seg net: v2.onnx", "none", "hog", v};
  } else if constexpr (std::is_enum_v<T>) {
    std::vector<T> others;
    for (const auto& [value, name] : config_enum_names(T{})) {
      if (value != v) others.push_back(value);
    }
    return others;
  } else if constexpr (std::is_integral_v<T>) {
    return {static_cast<T>(v + 1), static_cast<T>(v - 1), static_cast<T>(v + 2)};
  } else {  // awkward decimals on purpose: the printed text must read back exactly
    const T third = T(1) / T(3);
    return {v * T(0.9) + T(0.0123),
            v * T(1.1) + T(0.0123),
            v * T(0.9),
            v * T(1.1),
            v + third,
            v - third,
            third};
  }
}

TEST(PipelineConfigFile, EveryFieldRoundTripsAtANonDefaultValue) {
  const size_t count = fields_of(PipelineConfig{}).size();
  ASSERT_GT(count, 50u);
  for (size_t i = 0; i < count; ++i) {
    PipelineConfig c;
    std::string name;
    bool changed = false;
    size_t k = 0;
    visit_pipeline_config_fields(c, [&](std::string_view n, auto& field, const char*) {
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
    const PipelineConfig back = parse_ok(format_pipeline_config(c));
    expect_same_fields(c, back);
  }
}

TEST(PipelineConfigFile, OverridesNestedValuesAndKeepsTheBase) {
  PipelineConfig base;
  base.mapping.window_size = 3;
  const PipelineConfig c = parse_ok(
      "processing:\n  width: 160\ntracking:\n  fine_enabled: false\n  coarse:\n"
      "    pyramid_levels: 2\n    photo_weight: 0.25\nmapping:\n  seed: 4000000000\n"
      "raster:\n  alpha_min: 0.01\ntracking_threads: 2\nkeyframes:\n",
      base);
  PipelineConfig expected = base;
  expected.processing.width = 160;
  expected.tracking.fine_enabled = false;
  expected.tracking.coarse.pyramid_levels = 2;
  expected.tracking.coarse.photo_weight = 0.25;
  expected.mapping.seed = 4000000000u;
  expected.raster.alpha_min = 0.01f;
  expected.tracking_threads = 2;
  expect_same_fields(expected, c);
  expect_same_fields(base, parse_ok("", base));
  expect_same_fields(base, parse_ok("# only a comment\n", base));
}

TEST(PipelineConfigFile, UnknownKeyIsNamed) {
  EXPECT_EQ(parse_error("tracking:\n  coarse:\n    pyramid_level: 3\n").detail,
            "unknown key tracking.coarse.pyramid_level");
  const Error e = parse_error("trackng:\n  budget_ms: 3\n");
  EXPECT_EQ(e.code, ErrorCode::kParseError);
  EXPECT_EQ(e.detail, "unknown key trackng");
  EXPECT_EQ(parse_error("mapping:\n  coarse:\n    x: 1\n").detail, "unknown key mapping.coarse");
  // Threads are not a rasterizer setting (the service gives each side its pool).
  EXPECT_EQ(parse_error("raster:\n  num_threads: 4\n").detail, "unknown key raster.num_threads");
  EXPECT_EQ(parse_error("mapping:\n  seed: 1\n  seed: 2\n").detail, "duplicate key mapping.seed");
}

TEST(PipelineConfigFile, WrongTypeIsNamed) {
  const Error e = parse_error("tracking:\n  budget_ms: fast\n");
  EXPECT_EQ(e.code, ErrorCode::kParseError);
  EXPECT_EQ(e.detail, "tracking.budget_ms: expected a number, got 'fast'");
  EXPECT_EQ(parse_error("tracking:\n  coarse:\n    pyramid_levels: 3.5\n").detail,
            "tracking.coarse.pyramid_levels: expected an integer, got '3.5'");
  EXPECT_EQ(parse_error("tracking:\n  fine_enabled: yes\n").detail,
            "tracking.fine_enabled: expected true or false, got 'yes'");
  EXPECT_EQ(parse_error("mapping:\n  seed: -1\n").detail,
            "mapping.seed: expected a non-negative integer, got '-1'");
  EXPECT_EQ(parse_error("mapping:\n  budget_ms: '70'\n").detail,
            "mapping.budget_ms: expected a number, got the quoted string '70'");
  EXPECT_EQ(parse_error("processing:\n  width:\n    a: 1\n").detail,
            "processing.width: expected an integer, got a map");
  EXPECT_EQ(parse_error("processing:\n  width:\n").detail,
            "processing.width: expected an integer, got no value");
  EXPECT_EQ(parse_error("tracking: 5\n").detail, "tracking: expected a map of keys, got '5'");
  EXPECT_EQ(parse_error("- 1\n- 2\n").detail, "the top level: expected a map of keys, got a list");
  EXPECT_EQ(parse_error("processing:\n  width: 99999999999\n").detail,
            "processing.width: '99999999999' is out of range");
  EXPECT_EQ(parse_error("raster:\n  near_m: 1e50\n").detail,
            "raster.near_m: '1e50' is out of range");
  EXPECT_EQ(parse_error("raster:\n  near_m: inf\n").detail,
            "raster.near_m: expected a number, got 'inf'");
  EXPECT_EQ(parse_error("compaction:\n  method: fancy\n").detail,
            "compaction.method: expected masc, random, opacity, kmeans or none, got 'fancy'");
  EXPECT_EQ(parse_ok("compaction:\n  method: kmeans\n  merge_covariance: barycenter\n")
                .compaction.merge_covariance,
            MergeCovariance::kBarycenter);
}

TEST(PipelineConfigFile, ValidateErrorSurfacesWithTheFieldName) {
  Error e = parse_error("tracking:\n  coarse:\n    pyramid_levels: 0\n");
  EXPECT_EQ(e.code, ErrorCode::kInvalidArgument);
  EXPECT_NE(e.detail.find("tracking.coarse.pyramid_levels"), std::string::npos) << e.detail;
  e = parse_error("tracking_threads: 0\n");
  EXPECT_EQ(e.code, ErrorCode::kInvalidArgument);
  EXPECT_NE(e.detail.find("tracking_threads"), std::string::npos) << e.detail;
  e = parse_error("tracking:\n  budget_ms: .inf\n");  // YAML infinity parses; validate refuses it
  EXPECT_EQ(e.code, ErrorCode::kInvalidArgument);
  EXPECT_NE(e.detail.find("tracking.budget_ms"), std::string::npos) << e.detail;
}

TEST(PipelineConfigFile, SyntaxErrorGivesTheLine) {
  const Error e = parse_error("tracking:\n  coarse: [1\n");
  EXPECT_EQ(e.code, ErrorCode::kParseError);
  EXPECT_EQ(e.detail.rfind("YAML syntax error at line ", 0), 0u) << e.detail;
}

TEST(PipelineConfigFile, DeployFileIsTheDefaults) {
  const fs::path path = kSourceRoot / "deploy/config/slam.yaml";
  test::expect_generated_file(path, format_pipeline_config(PipelineConfig{}),
                              "splatmap_slam.yaml.expected",
                              "format_pipeline_config(PipelineConfig{})");
  Result<PipelineConfig> loaded = load_pipeline_config_file(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  expect_same_fields(PipelineConfig{}, *loaded);
}

TEST(PipelineConfigFile, LoadErrorsNameThePath) {
  const fs::path dir =
      fs::temp_directory_path() / ("splatmap_test_config_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Result<PipelineConfig> r = load_pipeline_config_file(dir / "absent.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kMissingFile);
  EXPECT_NE(r.error().detail.find((dir / "absent.yaml").string()), std::string::npos);
  r = load_pipeline_config_file(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kUnreadable);
  EXPECT_NE(r.error().detail.find(dir.string()), std::string::npos);
  std::ofstream(dir / "bad.yaml") << "mapping:\n  window_size: many\n";
  r = load_pipeline_config_file(dir / "bad.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kParseError);
  EXPECT_EQ(r.error().detail,
            (dir / "bad.yaml").string() + ": mapping.window_size: expected an integer, got 'many'");
  fs::remove_all(dir);
}

// ---- The table against the structs: every `///`-documented member of each config struct is in
// the table once, with the same doc text (continuation `///<` lines joined by a space).

constexpr test::ConfigStructSpec kStructs[] = {
    {"core/frame/processed_frame.hpp", "ProcessingConfig", "processing."},
    {"core/tracking/tracker.hpp", "TrackerConfig", "tracking."},
    {"core/tracking/coarse_tracker.hpp", "CoarseTrackerConfig", "tracking.coarse."},
    {"core/tracking/fine_tracker.hpp", "FineTrackerConfig", "tracking.fine."},
    {"core/pipeline/keyframe_selector.hpp", "KeyframeConfig", "keyframes."},
    {"core/mapping/mapper.hpp", "MapperConfig", "mapping."},
    {"core/mapping/map_budget.hpp", "MapBudgetConfig", "map_budget."},
    {"core/compaction/compaction.hpp", "CompactionConfig", "compaction."},
    {"core/masking/masking_config.hpp", "MaskingConfig", "masking."},
    {"core/raster/rasterizer.hpp", "RasterConfig", "raster."},
    {"core/pipeline/slam_pipeline.hpp", "PipelineConfig", ""},
};

TEST(PipelineConfigFile, TableListsEveryFieldOfTheStructs) {
  std::map<std::string, std::string> from_headers, from_table;
  test::scan_config_structs(kSourceRoot, kStructs, from_headers);
  for (const UnlistedConfigField& f : kUnlistedConfigFields) {
    EXPECT_EQ(from_headers.erase(std::string(f.name)), 1u) << f.name << " is not a field";
  }
  const PipelineConfig defaults;
  visit_pipeline_config_fields(defaults, [&](std::string_view n, const auto&, const char* doc) {
    EXPECT_TRUE(from_table.emplace(std::string(n), doc).second) << n << " listed twice";
  });
  for (const auto& [name, doc] : from_headers) {
    const auto it = from_table.find(name);
    if (it == from_table.end()) {
      ADD_FAILURE() << name << " is in the struct but not in visit_pipeline_config_fields()";
    } else {
      EXPECT_EQ(it->second, doc) << name << ": doc differs from the struct's comment";
    }
  }
  for (const auto& [name, doc] : from_table) {
    EXPECT_TRUE(from_headers.count(name)) << name << " is in the table but not in the structs";
  }
}

}  // namespace
}  // namespace splatmap
