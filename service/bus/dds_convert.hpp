#pragma once
// The DDS converter (the one place that includes the idlc-generated C types): pipeline values <->
// DDS samples, ROS 2-compatible where a ROS type exists (see idl/dds/*.idl).
//
// The C samples returned here do not own their strings and arrays: they point into the
// arguments (or a caller-owned buffer), which must outlive the sample and are never written
// through. That keeps publishing free of per-call copies.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/common/status.hpp"
#include "core/geometry/se3.hpp"
#include "core/map/gaussian_map.hpp"
#include "ros_image.h"
#include "ros_point_cloud.h"
#include "ros_pose.h"
#include "ros_tf.h"
#include "service/bus/bus_messages.hpp"
#include "service/bus/mask_inbox.hpp"
#include "splatmap_msgs.h"

namespace splatmap::bus {

/// ROS builtin_interfaces/Time of a time in seconds (nanoseconds rounded, carried into sec).
builtin_interfaces_msg_dds__Time_ to_ros_time(double t_s);
/// Seconds of a ROS time.
double from_ros_time(const builtin_interfaces_msg_dds__Time_& stamp);

/// geometry_msgs/PoseStamped of camera-to-map pose T_w_c at t_s in frame `frame_id`.
geometry_msgs_msg_dds__PoseStamped_ to_ros_pose(double t_s, const SE3& T_w_c,
                                                const std::string& frame_id);

/// Camera-to-map pose of a PoseStamped sample.
SE3 from_ros_pose(const geometry_msgs_msg_dds__PoseStamped_& msg);

/// geometry_msgs/TransformStamped `frame_id` -> `child_frame_id` of T_w_c (the pose of the
/// child in the parent frame, as tf2 defines it) at t_s.
geometry_msgs_msg_dds__TransformStamped_ to_ros_transform(double t_s, const SE3& T_w_c,
                                                          const std::string& frame_id,
                                                          const std::string& child_frame_id);

/// tf2_msgs/TFMessage holding the single transform `transform` (the sample points to it).
tf2_msgs_msg_dds__TFMessage_ to_ros_tf(const geometry_msgs_msg_dds__TransformStamped_& transform);

/// Bytes per point of the map cloud: x, y, z, rgb as float32.
inline constexpr uint32_t kPointCloudPointStep = 16;

/// Colour (0..1 per channel, clamped) packed as the float32 "rgb" field rviz reads: the bits
/// of the float are 0x00RRGGBB.
float pack_rviz_rgb(float r, float g, float b);

/// sensor_msgs/PointCloud2 of the Gaussian centres with their DC colour (height 1, dense,
/// little-endian, fields x y z rgb). The point data is written into `buffer` (resized; reuse it
/// across calls to avoid reallocating); the field descriptions are static.
sensor_msgs_msg_dds__PointCloud2_ to_point_cloud(const GaussianMap& map, double t_s,
                                                 const std::string& frame_id,
                                                 std::vector<uint8_t>& buffer);

/// splatmap::msg::Status of a status message (its strings point into `status`).
splatmap_msg_Status to_dds_status(const StatusMessage& status);
/// Status message of a received sample (t_s from the stamp, nanosecond resolution).
StatusMessage from_dds_status(const splatmap_msg_Status& msg);

/// Largest mask side the mask reader accepts, pixels (a bigger header is refused, not allocated).
inline constexpr uint32_t kMaxMaskSide = 8192;

/// Puts a sensor_msgs/Image mask (mono8 or 8UC1, non-zero = dynamic; ros_image.idl) into
/// `inbox` at its header stamp. An image that is not such a mask (another encoding, a zero or
/// oversized side, step < width, data shorter than step * height) is refused: the error says why
/// and nothing is stored.
Status put_mask_image(const sensor_msgs_msg_dds__Image_& msg, MaskInbox& inbox);

/// Chunks of a snapshot of n Gaussians with `chunk_gaussians` (>= 1) per chunk; an empty map is
/// one empty chunk.
uint32_t snapshot_chunk_count(size_t n, uint32_t chunk_gaussians);

/// Chunk `chunk_index` (< snapshot_chunk_count) of the snapshot of `map` in frame `frame_id`:
/// its arrays point into *map.map.
splatmap_msg_MapSnapshotChunk to_snapshot_chunk(const MapMessage& map, const std::string& frame_id,
                                                uint32_t chunk_gaussians, uint32_t chunk_index);

/// A snapshot assembled from its chunks.
struct AssembledMap {
  int64_t version = 0;
  double t_s = 0.0;      ///< stamp of the snapshot, seconds
  std::string frame_id;  ///< frame of the means
  GaussianMap map;
};

/// Collects received MapSnapshotChunk samples (in any order, versions interleaved) and yields
/// a map once every chunk of one version has arrived (see idl/dds/splatmap_msgs.idl). Partial
/// versions older than a completed one are dropped. Not thread-safe.
class MapAssembler {
 public:
  /// Copies the chunk's arrays. Returns the map when this chunk completes its version, nullopt
  /// while the version is incomplete, or kParseError for a chunk that is inconsistent in itself
  /// or with earlier chunks of its version (it is ignored).
  Result<std::optional<AssembledMap>> add(const splatmap_msg_MapSnapshotChunk& chunk);

  /// Versions currently partially received.
  size_t pending_versions() const { return partials_.size(); }

 private:
  struct Partial {
    uint32_t chunk_count = 0;
    uint32_t chunks_received = 0;
    size_t gaussians_received = 0;
    std::vector<uint8_t> received;  // [chunk_count] 1 once chunk i arrived
    AssembledMap result;
  };
  std::map<int64_t, Partial> partials_;
};

}  // namespace splatmap::bus
