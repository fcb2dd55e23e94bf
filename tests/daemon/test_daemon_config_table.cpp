// The daemon's field table against the structs: every documented member of each config struct
// is in visit_daemon_config_fields() once, with the same doc text (the scan follows
// tests/service/test_pipeline_config.cpp's, which does the same for the pipeline alone).

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include "service/config/daemon_config_file.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

const fs::path kSourceRoot = (fs::path(SPLATMAP_TEST_SOURCE_DIR) / "..").lexically_normal();

struct StructSpec {
  const char* header;
  const char* name;
  const char* prefix;
};
constexpr StructSpec kStructs[] = {
    {"service/daemon/daemon_config.hpp", "DaemonConfig", ""},
    {"drivers/source_factory.hpp", "SourceConfig", "source."},
    {"drivers/dataset/paced_source.hpp", "PacingConfig", "source.pacing."},
    {"drivers/dataset/tum_source.hpp", "TumConfig", "source.tum."},
    {"drivers/dataset/replica_source.hpp", "ReplicaConfig", "source.replica."},
    {"drivers/synthetic/synthetic_config.hpp", "SyntheticConfig", "source.synthetic."},
    {"service/runtime/slam_runner.hpp", "RunnerConfig", "runner."},
    {"service/bus/dds_bus.hpp", "DdsConfig", "bus.dds."},
    {"service/bus/lcm_bus.hpp", "LcmConfig", "bus.lcm."},
    {"service/daemon/snapshot_store.hpp", "SnapshotConfig", "snapshots."},
    {"service/daemon/daemon_config.hpp", "PublishConfig", "publish."},
    {"service/daemon/daemon_config.hpp", "LoggingConfig", "logging."},
    {"core/pipeline/slam_pipeline.hpp", "PipelineConfig", "pipeline."},
    {"core/frame/processed_frame.hpp", "ProcessingConfig", "pipeline.processing."},
    {"core/tracking/tracker.hpp", "TrackerConfig", "pipeline.tracking."},
    {"core/tracking/coarse_tracker.hpp", "CoarseTrackerConfig", "pipeline.tracking.coarse."},
    {"core/tracking/fine_tracker.hpp", "FineTrackerConfig", "pipeline.tracking.fine."},
    {"core/pipeline/keyframe_selector.hpp", "KeyframeConfig", "pipeline.keyframes."},
    {"core/mapping/mapper.hpp", "MapperConfig", "pipeline.mapping."},
    {"core/raster/rasterizer.hpp", "RasterConfig", "pipeline.raster."},
};

/// Data members of `spec`'s struct: dotted name -> doc (a `///<` after the member, or `///`
/// lines above it); members of a config struct type are sections, which must be in kStructs.
void scan_struct(const StructSpec& spec, std::map<std::string, std::string>& out) {
  std::ifstream in(kSourceRoot / spec.header);
  ASSERT_TRUE(in) << spec.header;
  const std::regex open("^struct " + std::string(spec.name) + " \\{");
  const std::regex member(
      R"(^\s*([A-Za-z_][\w:<>]*)\s+([a-z_]\w*)\s*(=[^;]*|\{[^;]*\})?;\s*(///<\s*(.*))?$)");
  const std::regex continuation(R"(^\s*///<?\s*(.*)$)");
  std::string line, pending_doc, last;
  int depth = 0;
  while (depth == 0 && std::getline(in, line)) depth = std::regex_search(line, open) ? 1 : 0;
  ASSERT_EQ(depth, 1) << "struct " << spec.name << " not found in " << spec.header;
  std::smatch m;
  while (depth > 0 && std::getline(in, line)) {
    if (depth == 1 && std::regex_match(line, m, member)) {
      last = spec.prefix + m[2].str();
      const std::string type = m[1].str();
      if (type.size() > 6 && type.ends_with("Config")) {
        const std::string nested = type.substr(type.rfind(':') + 1);
        const bool scanned = std::any_of(std::begin(kStructs), std::end(kStructs),
                                         [&](const StructSpec& s) { return nested == s.name; });
        EXPECT_TRUE(scanned) << last << ": nested config " << type << " is not in kStructs";
        last.clear();
      } else {
        out[last] = m[4].matched ? m[5].str() : pending_doc;
      }
      pending_doc.clear();
    } else if (depth == 1 && std::regex_match(line, m, continuation)) {
      if (line.find("///<") != std::string::npos && !last.empty()) {
        out[last] += " " + m[1].str();  // continuation of the previous member's doc
      } else {
        pending_doc += (pending_doc.empty() ? "" : " ") + m[1].str();  // doc above a member
      }
    } else {
      last.clear();
      pending_doc.clear();
    }
    depth += static_cast<int>(std::count(line.begin(), line.end(), '{')) -
             static_cast<int>(std::count(line.begin(), line.end(), '}'));
  }
}

TEST(DaemonConfigTable, ListsEveryFieldOfTheStructs) {
  std::map<std::string, std::string> from_headers, from_table;
  for (const StructSpec& spec : kStructs) scan_struct(spec, from_headers);
  ASSERT_GT(from_headers.size(), 100u);
  for (const UnlistedConfigField& f : kUnlistedDaemonConfigFields) {
    EXPECT_EQ(from_headers.erase(std::string(f.name)), 1u) << f.name << " is not a field";
  }
  for (const UnlistedConfigField& f : kUnlistedConfigFields) {
    const std::string name = "pipeline." + std::string(f.name);
    EXPECT_EQ(from_headers.erase(name), 1u) << name << " is not a field";
  }
  const DaemonConfig defaults;
  visit_daemon_config_fields(defaults, [&](std::string_view n, const auto&, const char* doc) {
    EXPECT_TRUE(from_table.emplace(std::string(n), doc).second) << n << " listed twice";
  });
  for (const auto& [name, doc] : from_headers) {
    const auto it = from_table.find(name);
    if (it == from_table.end()) {
      ADD_FAILURE() << name << " is in the struct but not in visit_daemon_config_fields()";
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
