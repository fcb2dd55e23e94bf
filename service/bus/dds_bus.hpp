#pragma once
// The daemon's Cyclone DDS side: one participant, its topics and writers (thin RAII over the C
// API). Topics (names configurable):
//   rt/splatmap/pose        geometry_msgs/PoseStamped (ROS 2-compatible), reliable, KEEP_LAST
//   rt/tf                   tf2_msgs/TFMessage, map_frame -> camera_frame
//   rt/splatmap/map_points  sensor_msgs/PointCloud2 of Gaussian centres with rgb, latched
//                           (RELIABLE + TRANSIENT_LOCAL + KEEP_LAST 1)
//   splatmap/status         splatmap::msg::Status
//   splatmap/map_snapshot   splatmap::msg::MapSnapshotChunk, keyed by chunk_index, latched per
//                           chunk; a reader assembles the chunks of one version (see the IDL)
// and, when open() is given a MaskInbox (pipeline.masking.semantic: bus), one reader:
//   rt/splatmap/dynamic_mask sensor_msgs/Image mono8 masks of an external segmenter, reliable,
//                           volatile (mask_inbox.hpp; tests/interop/mask_publisher.py)
// Every publish_* is safe to call from any thread (Cyclone writers are thread-safe); the daemon
// calls them from its publisher threads, never from tracking.

#include <cstdint>
#include <memory>
#include <string>

#include "core/common/status.hpp"
#include "service/bus/bus_messages.hpp"
#include "service/bus/mask_inbox.hpp"

namespace splatmap::bus {

struct DdsConfig {
  bool enabled = true;     ///< publish on Cyclone DDS (CYCLONEDDS_URI selects the network)
  bool required = false;   ///< false: if DDS cannot start, log it and run without; true: exit
  uint32_t domain_id = 0;  ///< DDS domain (ROS_DOMAIN_ID)
  std::string pose_topic = "rt/splatmap/pose";              ///< PoseStamped topic ("" = off)
  std::string tf_topic = "rt/tf";                           ///< TFMessage topic ("" = off)
  std::string map_points_topic = "rt/splatmap/map_points";  ///< PointCloud2 topic ("" = off)
  std::string status_topic = "splatmap/status";             ///< status topic ("" = off)
  std::string snapshot_topic = "splatmap/map_snapshot";     ///< snapshot topic ("" = off)
  std::string map_frame = "map";                            ///< frame id of poses and maps
  std::string camera_frame = "camera";                      ///< child frame id of the tf
  bool pose_reliable = true;  ///< RELIABLE pose writer (matches reliable and best-effort readers)
  int pose_history = 10;      ///< KEEP_LAST depth of the pose writer (>= 1)
  int snapshot_chunk_gaussians = 16384;                 ///< Gaussians per snapshot chunk (>= 1)
  std::string mask_topic = "rt/splatmap/dynamic_mask";  ///< Image masks read for semantic bus
  int mask_queue = 16;          ///< masks kept for matching to frames (>= 1)
  double mask_max_dt_ms = 5.0;  ///< mask-to-frame stamp tolerance, ms, (0, 1000]
  double mask_wait_ms = 50.0;   ///< longest wait of tracking for a mask, ms, [0, 10000]

  /// Errors name the field ("bus.dds.pose_history must be >= 1, got 0").
  Status validate() const;
};

class DdsBus {
 public:
  /// Creates the participant, topics and writers; the error says what failed (kIoError).
  /// With `masks` (which must outlive the bus), a reader on mask_topic fills it.
  static Result<std::unique_ptr<DdsBus>> open(const DdsConfig& config, MaskInbox* masks = nullptr);
  ~DdsBus();
  DdsBus(const DdsBus&) = delete;
  DdsBus& operator=(const DdsBus&) = delete;

  /// PoseStamped, and the tf when tf_topic is set.
  Status publish_pose(const PoseMessage& pose);
  Status publish_status(const StatusMessage& status);
  /// PointCloud2 of the centres and the chunked snapshot (the chunks of a previous, larger
  /// version that the new one does not overwrite are disposed).
  Status publish_map(const MapMessage& map);

 private:
  struct Impl;
  explicit DdsBus(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace splatmap::bus
