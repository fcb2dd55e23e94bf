#pragma once
// What the daemon publishes, independent of the bus: each bus's converter turns these into its
// own message types (dds_convert.cpp, lcm_convert.cpp).

#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"
#include "core/mapping/map_budget.hpp"
#include "core/tracking/tracker.hpp"

namespace splatmap::bus {

/// One tracked frame's pose (rt/splatmap/pose, rt/tf, SPLATMAP_POSE).
struct PoseMessage {
  int64_t frame_index = 0;
  double t_s = 0.0;  ///< the frame's capture time, seconds (the stamp of every message)
  SE3 T_w_c;         ///< camera-to-map
  TrackingState state = TrackingState::kInitializing;
};

/// Dynamic-object masking in the status (core/masking).
struct MaskingCounts {
  double masked_fraction = 0.0;  ///< pixels M'_sem masked in the last tracked frame
  double mask_iou = std::numeric_limits<double>::quiet_NaN();  ///< mean dynamic IoU of M'_sem
                                                               ///< vs the source's masks
  int64_t prior_failures = 0;  ///< frames whose semantic prior failed (bus: no mask in time)
  int64_t masks_received = 0;  ///< masks read from the bus (masking.semantic bus)
  int64_t masks_rejected = 0;  ///< bus messages that were not usable masks
  int64_t breaker_trips = 0;   ///< keyframes whose geometric mask the circuit breaker turned off
};

/// Periodic daemon status (splatmap/status, SPLATMAP_STATUS).
struct StatusMessage {
  double t_s = 0.0;          ///< capture time of the last tracked frame, seconds
  double uptime_s = 0.0;     ///< seconds since the daemon started
  int64_t frame_index = -1;  ///< last tracked frame (-1 = none yet)
  TrackingState state = TrackingState::kInitializing;
  TrackingQuality quality;  ///< of the last tracked frame
  double fps = 0.0;         ///< tracked frames per second over the last status period
  int64_t map_size = 0;     ///< Gaussians in the latest map
  int64_t map_version = 0;  ///< publication count of the latest map
  double rss_mib = 0.0;     ///< resident memory, MiB
  int64_t map_cap = 0;      ///< cap on the map's Gaussians in force (0 = none)
  int64_t compactions = 0;  ///< map compaction runs
  int64_t throttled = 0;    ///< Gaussians expansion did not add because of the cap
  MapMemory map_memory;     ///< bytes that grow with the map, by owner (map_budget.hpp)
  MaskingCounts masking;    ///< dynamic-object masking
  int64_t frames_read = 0;
  int64_t frames_skipped = 0;  ///< bad frames skipped by the source (corrupt, missing depth)
  int64_t frames_dropped = 0;  ///< frames dropped because tracking fell behind
  int64_t keyframes = 0;
  int64_t keyframes_dropped = 0;  ///< keyframes dropped because mapping fell behind
  int64_t lost_frames = 0;
  int64_t publish_dropped = 0;  ///< messages dropped because a publisher fell behind
  int64_t errors = 0;           ///< other errors (bus sends, snapshot writes)
  std::string source;           ///< source name
  std::string source_state;     ///< "streaming", "refining", "ended", "idle", "error"
};

/// Largest map a receiver assembles (about 3.7 GB at SH degree 0): a chunk announcing more is
/// refused instead of allocating what a corrupt or hostile header asks for.
inline constexpr uint32_t kMaxMapGaussians = uint32_t{1} << 26;

/// A published map (rt/splatmap/map_points, splatmap/map_snapshot, SPLATMAP_MAP).
struct MapMessage {
  int64_t version = 0;  ///< SlamPipeline publication count; increases with every new map
  double t_s = 0.0;     ///< capture time of the last frame tracked before the snapshot
  std::shared_ptr<const GaussianMap> map;  ///< never null when published
};

}  // namespace splatmap::bus
