#pragma once
// Map snapshots on disk, in the daemon's state directory:
//   <state_dir>/snapshots/snap-000042/{map.ply, trajectory.txt, manifest.json}
//   <state_dir>/snapshots/latest      one line: the name of the newest complete snapshot
// A snapshot is written into "snap-000042.tmp/" (each file fsynced), renamed to its final name,
// then "latest" is replaced atomically (temp file + rename), and only then are snapshots beyond
// the newest `keep` deleted. A crash at any point leaves "latest" naming a complete snapshot;
// load_latest() also falls back to the newest complete folder if "latest" is missing or bad.

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/common/status.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/trajectory/trajectory.hpp"

namespace splatmap {

struct SnapshotConfig {
  std::string state_dir = "/var/lib/splatmapd";  ///< snapshots go to <state_dir>/snapshots
  double period_s = 60.0;   ///< seconds between periodic snapshots; <= 0 = only on shutdown
  int keep = 3;             ///< snapshots kept on disk (>= 1)
  bool on_shutdown = true;  ///< write one when the daemon stops

  /// Errors name the field ("snapshots.keep must be >= 1, got 0").
  Status validate() const;
};

/// What a snapshot's manifest.json holds besides its files.
struct SnapshotManifest {
  int64_t sequence = 0;      ///< snapshot number in the state directory (the folder's number)
  int64_t map_version = 0;   ///< SlamPipeline map publication count
  int64_t frame_index = -1;  ///< last tracked frame
  double t_s = 0.0;          ///< its capture time, seconds
  SE3 last_T_w_c;            ///< its camera-to-map pose
  int64_t map_size = 0;      ///< Gaussians in map.ply
  std::string source;        ///< source name
  std::string created_utc;   ///< wall-clock time of writing, ISO 8601
};

struct LoadedSnapshot {
  std::filesystem::path dir;
  SnapshotManifest manifest;
  GaussianMap map;
  Trajectory trajectory;
};

class SnapshotStore {
 public:
  /// Uses <state_dir>/snapshots (created on the first write).
  SnapshotStore(const std::filesystem::path& state_dir, int keep);

  /// Writes the next snapshot (its sequence number is set here and returned in the path's
  /// name); the error says which file failed (kIoError). The map must validate.
  Result<std::filesystem::path> write(const GaussianMap& map, const Trajectory& trajectory,
                                      SnapshotManifest manifest);

  /// The newest complete snapshot; kMissingFile when there is none.
  Result<LoadedSnapshot> load_latest() const;

 private:
  std::filesystem::path dir_;
  int keep_;
  int64_t next_sequence_ = -1;  // found on the first write
};

}  // namespace splatmap
