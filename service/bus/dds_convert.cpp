#include "service/bus/dds_convert.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace splatmap::bus {
namespace {

constexpr int64_t kNsPerS = 1000000000;
constexpr uint8_t kPointFieldFloat32 = 7;  // sensor_msgs/PointField FLOAT32

// C type fields are char*; the samples are only read (serialised), never written through.
char* c_str(const std::string& s) { return const_cast<char*>(s.c_str()); }

static_assert(static_cast<uint8_t>(TrackingState::kInitializing) ==
              splatmap_msg_TRACKING_STATE_INITIALIZING);
static_assert(static_cast<uint8_t>(TrackingState::kTracking) ==
              splatmap_msg_TRACKING_STATE_TRACKING);
static_assert(static_cast<uint8_t>(TrackingState::kLost) == splatmap_msg_TRACKING_STATE_LOST);
static_assert(static_cast<uint8_t>(TrackingState::kRecovered) ==
              splatmap_msg_TRACKING_STATE_RECOVERED);
static_assert(static_cast<uint8_t>(TrackingState::kNewSegment) ==
              splatmap_msg_TRACKING_STATE_NEW_SEGMENT);

uint8_t to_u8_colour(float c) {
  return static_cast<uint8_t>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

builtin_interfaces_msg_dds__Time_ to_ros_time(double t_s) {
  const int64_t ns = static_cast<int64_t>(std::llround(t_s * 1e9));
  builtin_interfaces_msg_dds__Time_ out{};
  out.sec = static_cast<int32_t>(ns / kNsPerS);
  out.nanosec = static_cast<uint32_t>(ns % kNsPerS);
  return out;
}

double from_ros_time(const builtin_interfaces_msg_dds__Time_& stamp) {
  return static_cast<double>(stamp.sec) + static_cast<double>(stamp.nanosec) * 1e-9;
}

geometry_msgs_msg_dds__PoseStamped_ to_ros_pose(double t_s, const SE3& T_w_c,
                                                const std::string& frame_id) {
  geometry_msgs_msg_dds__PoseStamped_ msg{};
  msg.header.stamp = to_ros_time(t_s);
  msg.header.frame_id = c_str(frame_id);
  const Eigen::Vector3d& t = T_w_c.translation();
  const Eigen::Quaterniond& q = T_w_c.rotation();
  msg.pose.position = {t.x(), t.y(), t.z()};
  msg.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
  return msg;
}

SE3 from_ros_pose(const geometry_msgs_msg_dds__PoseStamped_& msg) {
  const auto& o = msg.pose.orientation;
  const auto& p = msg.pose.position;
  return SE3(Eigen::Quaterniond(o.w, o.x, o.y, o.z).normalized(), Eigen::Vector3d(p.x, p.y, p.z));
}

geometry_msgs_msg_dds__TransformStamped_ to_ros_transform(double t_s, const SE3& T_w_c,
                                                          const std::string& frame_id,
                                                          const std::string& child_frame_id) {
  geometry_msgs_msg_dds__TransformStamped_ msg{};
  msg.header.stamp = to_ros_time(t_s);
  msg.header.frame_id = c_str(frame_id);
  msg.child_frame_id = c_str(child_frame_id);
  const Eigen::Vector3d& t = T_w_c.translation();
  const Eigen::Quaterniond& q = T_w_c.rotation();
  msg.transform.translation = {t.x(), t.y(), t.z()};
  msg.transform.rotation = {q.x(), q.y(), q.z(), q.w()};
  return msg;
}

tf2_msgs_msg_dds__TFMessage_ to_ros_tf(const geometry_msgs_msg_dds__TransformStamped_& transform) {
  tf2_msgs_msg_dds__TFMessage_ msg{};
  msg.transforms._maximum = 1;
  msg.transforms._length = 1;
  msg.transforms._buffer = const_cast<geometry_msgs_msg_dds__TransformStamped_*>(&transform);
  msg.transforms._release = false;
  return msg;
}

float pack_rviz_rgb(float r, float g, float b) {
  const uint32_t bits = (uint32_t{to_u8_colour(r)} << 16) | (uint32_t{to_u8_colour(g)} << 8) |
                        uint32_t{to_u8_colour(b)};
  return std::bit_cast<float>(bits);
}

sensor_msgs_msg_dds__PointCloud2_ to_point_cloud(const GaussianMap& map, double t_s,
                                                 const std::string& frame_id,
                                                 std::vector<uint8_t>& buffer) {
  static sensor_msgs_msg_dds__PointField_ fields[4] = {
      {const_cast<char*>("x"), 0, kPointFieldFloat32, 1},
      {const_cast<char*>("y"), 4, kPointFieldFloat32, 1},
      {const_cast<char*>("z"), 8, kPointFieldFloat32, 1},
      {const_cast<char*>("rgb"), 12, kPointFieldFloat32, 1},
  };
  static_assert(std::endian::native == std::endian::little, "PointCloud2 data is little-endian");
  const size_t n = map.size();
  buffer.resize(n * kPointCloudPointStep);
  const std::span<const float> means = map.means();
  const std::span<const float> sh_dc = map.sh_dc();
  for (size_t i = 0; i < n; ++i) {
    float point[4] = {means[3 * i], means[3 * i + 1], means[3 * i + 2],
                      pack_rviz_rgb(sh_dc_to_rgb(sh_dc[3 * i]), sh_dc_to_rgb(sh_dc[3 * i + 1]),
                                    sh_dc_to_rgb(sh_dc[3 * i + 2]))};
    std::memcpy(buffer.data() + i * kPointCloudPointStep, point, sizeof(point));
  }
  sensor_msgs_msg_dds__PointCloud2_ msg{};
  msg.header.stamp = to_ros_time(t_s);
  msg.header.frame_id = c_str(frame_id);
  msg.height = 1;
  msg.width = static_cast<uint32_t>(n);
  msg.fields = {4, 4, fields, false};
  msg.is_bigendian = false;
  msg.point_step = kPointCloudPointStep;
  msg.row_step = static_cast<uint32_t>(n) * kPointCloudPointStep;
  msg.data = {static_cast<uint32_t>(buffer.size()), static_cast<uint32_t>(buffer.size()),
              buffer.data(), false};
  msg.is_dense = true;
  return msg;
}

splatmap_msg_Status to_dds_status(const StatusMessage& status) {
  splatmap_msg_Status msg{};
  msg.stamp = to_ros_time(status.t_s);
  msg.uptime_s = status.uptime_s;
  msg.frame_index = status.frame_index;
  msg.tracking_state = static_cast<uint8_t>(status.state);
  msg.inlier_ratio = status.quality.inlier_ratio;
  msg.coverage = status.quality.coverage;
  msg.rms_geo_m = status.quality.rms_geo_m;
  msg.rms_photo = status.quality.rms_photo;
  msg.coarse_iterations = status.quality.coarse_iterations;
  msg.fine_iterations = status.quality.fine_iterations;
  msg.fine_loss_initial = status.quality.fine_loss_initial;
  msg.fine_loss_final = status.quality.fine_loss_final;
  msg.fps = status.fps;
  msg.map_size = status.map_size;
  msg.map_version = status.map_version;
  msg.rss_mib = status.rss_mib;
  msg.map_cap = status.map_cap;
  msg.compactions = status.compactions;
  msg.throttled = status.throttled;
  msg.map_bytes_copies = status.map_memory.map_copies;
  msg.map_bytes_optimizer = status.map_memory.optimizer;
  msg.map_bytes_rasterizers = status.map_memory.rasterizers;
  msg.map_bytes_keyframes = status.map_memory.keyframes;
  msg.masked_fraction = status.masking.masked_fraction;
  msg.mask_iou = status.masking.mask_iou;
  msg.prior_failures = status.masking.prior_failures;
  msg.masks_received = status.masking.masks_received;
  msg.masks_rejected = status.masking.masks_rejected;
  msg.breaker_trips = status.masking.breaker_trips;
  msg.frames_read = status.frames_read;
  msg.frames_skipped = status.frames_skipped;
  msg.frames_dropped = status.frames_dropped;
  msg.keyframes = status.keyframes;
  msg.keyframes_dropped = status.keyframes_dropped;
  msg.lost_frames = status.lost_frames;
  msg.publish_dropped = status.publish_dropped;
  msg.errors = status.errors;
  msg.source = c_str(status.source);
  msg.source_state = c_str(status.source_state);
  return msg;
}

StatusMessage from_dds_status(const splatmap_msg_Status& msg) {
  StatusMessage status;
  status.t_s = from_ros_time(msg.stamp);
  status.uptime_s = msg.uptime_s;
  status.frame_index = msg.frame_index;
  status.state = static_cast<TrackingState>(msg.tracking_state);
  status.quality.inlier_ratio = msg.inlier_ratio;
  status.quality.coverage = msg.coverage;
  status.quality.rms_geo_m = msg.rms_geo_m;
  status.quality.rms_photo = msg.rms_photo;
  status.quality.coarse_iterations = msg.coarse_iterations;
  status.quality.fine_iterations = msg.fine_iterations;
  status.quality.fine_loss_initial = msg.fine_loss_initial;
  status.quality.fine_loss_final = msg.fine_loss_final;
  status.fps = msg.fps;
  status.map_size = msg.map_size;
  status.map_version = msg.map_version;
  status.rss_mib = msg.rss_mib;
  status.map_cap = msg.map_cap;
  status.compactions = msg.compactions;
  status.throttled = msg.throttled;
  status.map_memory = {msg.map_bytes_copies, msg.map_bytes_optimizer, msg.map_bytes_rasterizers,
                       msg.map_bytes_keyframes};
  status.masking.masked_fraction = msg.masked_fraction;
  status.masking.mask_iou = msg.mask_iou;
  status.masking.prior_failures = msg.prior_failures;
  status.masking.masks_received = msg.masks_received;
  status.masking.masks_rejected = msg.masks_rejected;
  status.masking.breaker_trips = msg.breaker_trips;
  status.frames_read = msg.frames_read;
  status.frames_skipped = msg.frames_skipped;
  status.frames_dropped = msg.frames_dropped;
  status.keyframes = msg.keyframes;
  status.keyframes_dropped = msg.keyframes_dropped;
  status.lost_frames = msg.lost_frames;
  status.publish_dropped = msg.publish_dropped;
  status.errors = msg.errors;
  status.source = msg.source != nullptr ? msg.source : "";
  status.source_state = msg.source_state != nullptr ? msg.source_state : "";
  return status;
}

Status put_mask_image(const sensor_msgs_msg_dds__Image_& msg, MaskInbox& inbox) {
  auto bad = [](const std::string& why) {
    return Error{ErrorCode::kInvalidArgument, "dynamic mask image: " + why};
  };
  const std::string encoding = msg.encoding != nullptr ? msg.encoding : "";
  if (encoding != "mono8" && encoding != "8UC1") {
    return bad("encoding must be mono8 or 8UC1, got '" + encoding + "'");
  }
  if (msg.width == 0 || msg.height == 0 || msg.width > kMaxMaskSide || msg.height > kMaxMaskSide) {
    return bad("size " + std::to_string(msg.width) + "x" + std::to_string(msg.height) +
               " outside 1.." + std::to_string(kMaxMaskSide));
  }
  if (msg.step < msg.width) {
    return bad("step " + std::to_string(msg.step) + " < width " + std::to_string(msg.width));
  }
  const uint64_t need = uint64_t{msg.step} * msg.height;
  if (msg.data._length < need || msg.data._buffer == nullptr) {
    return bad("data holds " + std::to_string(msg.data._length) + " bytes, step x height is " +
               std::to_string(need));
  }
  inbox.put(from_ros_time(msg.header.stamp), static_cast<int>(msg.width),
            static_cast<int>(msg.height), static_cast<int>(msg.step), msg.data._buffer);
  return std::nullopt;
}

}  // namespace splatmap::bus
