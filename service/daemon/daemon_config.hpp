#pragma once
// splatmapd's configuration: the source, the pipeline, the threads around it, the buses,
// snapshots and logging. Read from YAML by load_daemon_config_file() (the one loader,
// service/config/), printed by --print-config; deploy/config/splatmapd.yaml lists every key
// with its default and doc.

#include <cstdint>
#include <string>

#include "core/common/status.hpp"
#include "core/pipeline/slam_pipeline.hpp"
#include "drivers/source_factory.hpp"
#include "service/bus/dds_bus.hpp"
#include "service/bus/lcm_bus.hpp"
#include "service/daemon/snapshot_store.hpp"
#include "service/runtime/slam_runner.hpp"

namespace splatmap {

/// What the daemon does when a finite source (a log, the synthetic scene) ends.
enum class OnSourceEnd : uint8_t {
  kExit,  ///< final snapshot, then exit 0 (replays)
  kIdle,  ///< keep serving the last map until stopped
  kLoop,  ///< open the source again and keep going (soak tests)
};

struct LoggingConfig {
  std::string level = "info";  ///< trace, debug, info, warn, error
  std::string sink = "auto";   ///< auto (journald under systemd, else console), console, journald
  double status_period_s = 10.0;  ///< seconds between status lines and status messages (> 0)
};

struct PublishConfig {
  int pose_queue = 64;            ///< poses waiting for the publisher (>= 1); oldest dropped
  double map_period_s = 5.0;      ///< seconds between map publications (> 0)
  double stall_timeout_s = 10.0;  ///< watchdog not fed after this long without a frame (> 0)
};

struct DaemonConfig {
  /// source.spec etc.; --source overrides source.spec. Replays are paced in real time, like a
  /// camera (source.pacing.real_time = false processes a log as fast as possible).
  SourceConfig source{.synthetic = {},
                      .tum = {},
                      .replica = {},
                      .camera = {},
                      .pacing = {.real_time = true, .speed = 1.0}};
  /// what to do at the end of a finite source: exit, idle or loop
  OnSourceEnd on_source_end = OnSourceEnd::kExit;
  /// Live-like by default: capture -> drop-oldest queue, so tracking always gets the newest frame.
  RunnerConfig runner{.drop_frames = true};
  PipelineConfig pipeline;   ///< YAML section pipeline (the keys of deploy/config/slam.yaml)
  bus::DdsConfig dds;        ///< YAML section bus.dds
  bus::LcmConfig lcm;        ///< YAML section bus.lcm
  SnapshotConfig snapshots;  ///< YAML section snapshots
  PublishConfig publish;     ///< YAML section publish
  LoggingConfig logging;     ///< YAML section logging

  /// Checks every section; the error names the field and its bound.
  Status validate() const;
};

}  // namespace splatmap
