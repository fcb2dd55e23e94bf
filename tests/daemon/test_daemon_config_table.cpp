// The daemon's field table against the structs: every documented member of each config struct
// is in visit_daemon_config_fields() once, with the same doc text (tests/service/
// test_pipeline_config.cpp does the same for the pipeline alone, with the same scanner).

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "service/config/daemon_config_file.hpp"
#include "tests/support/config_table_scanner.hpp"

namespace splatmap {
namespace {

namespace fs = std::filesystem;

const fs::path kSourceRoot = (fs::path(SPLATMAP_TEST_SOURCE_DIR) / "..").lexically_normal();

constexpr test::ConfigStructSpec kStructs[] = {
    {"service/daemon/daemon_config.hpp", "DaemonConfig", ""},
    {"drivers/source_factory.hpp", "SourceConfig", "source."},
    {"drivers/dataset/paced_source.hpp", "PacingConfig", "source.pacing."},
    {"drivers/dataset/tum_source.hpp", "TumConfig", "source.tum."},
    {"drivers/dataset/replica_source.hpp", "ReplicaConfig", "source.replica."},
    {"drivers/synthetic/synthetic_config.hpp", "SyntheticConfig", "source.synthetic."},
    {"drivers/camera/camera_config.hpp", "CameraConfig", "source.camera."},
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
    {"core/mapping/map_budget.hpp", "MapBudgetConfig", "pipeline.map_budget."},
    {"core/compaction/compaction.hpp", "CompactionConfig", "pipeline.compaction."},
    {"core/masking/masking_config.hpp", "MaskingConfig", "pipeline.masking."},
    {"core/raster/rasterizer.hpp", "RasterConfig", "pipeline.raster."},
};

TEST(DaemonConfigTable, ListsEveryFieldOfTheStructs) {
  std::map<std::string, std::string> from_headers, from_table;
  test::scan_config_structs(kSourceRoot, kStructs, from_headers);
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
