#include "service/bus/dds_bus.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <mutex>
#include <sstream>
#include <vector>

#include "service/bus/dds_convert.hpp"

namespace splatmap::bus {
namespace {

/// Highest domain id whose DDSI port numbers fit in 16 bits (the ROS 2 bound as well).
constexpr uint32_t kMaxDomainId = 232;
/// How long a reliable pose/tf/status write may wait for slow readers before failing.
constexpr dds_duration_t kStreamMaxBlocking = DDS_MSECS(100);
/// How long each map write may wait for slow reliable readers (a chunk is megabytes).
constexpr dds_duration_t kMapMaxBlocking = DDS_SECS(2);
/// After each map sample (a chunk, the point cloud) the writer waits this long at most for the
/// readers' acks. A 200k map sent back to back (~14 MB of datagrams) overflowed a subscriber's
/// UDP receive buffer and delayed its poses behind retransmits (p99 11 ms); paced per chunk,
/// pose p99 stayed under 3 ms (tests/bench/bench_bus.cpp). The acks come with the next
/// heartbeat: deploy/cyclonedds/*.xml set HeartbeatInterval to 5 ms (100 ms default).
constexpr dds_duration_t kMapAckWait = DDS_MSECS(200);

struct WriterQos {
  bool reliable = true;
  int depth = 1;         // KEEP_LAST depth
  bool latched = false;  // TRANSIENT_LOCAL with a keep-last-1 durability service
};

Error dds_error(const std::string& what, dds_return_t rc) {
  return Error{ErrorCode::kIoError, what + ": " + dds_strretcode(rc)};
}

// A writer on `topic_name`, or 0 when the name is empty (topic off).
Result<dds_entity_t> create_writer(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                                   const std::string& topic_name, const WriterQos& wq) {
  if (topic_name.empty()) return dds_entity_t{0};
  const dds_entity_t topic =
      dds_create_topic(participant, desc, topic_name.c_str(), nullptr, nullptr);
  if (topic < 0) return dds_error("dds_create_topic " + topic_name, topic);
  dds_qos_t* qos = dds_create_qos();
  if (wq.reliable) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE,
                         wq.latched ? kMapMaxBlocking : kStreamMaxBlocking);
  } else {
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, wq.depth);
  if (wq.latched) {
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_durability_service(qos, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  }
  const dds_entity_t writer = dds_create_writer(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (writer < 0) return dds_error("dds_create_writer " + topic_name, writer);
  return writer;
}

/// Listener of the mask reader (Cyclone's receive thread): every sample into the inbox.
void on_mask_data(dds_entity_t reader, void* arg) {
  auto& inbox = *static_cast<MaskInbox*>(arg);
  void* samples[1] = {nullptr};  // loaned by Cyclone
  dds_sample_info_t infos[1];
  while (dds_take(reader, samples, infos, 1, 1) > 0) {
    if (infos[0].valid_data) {
      const auto& image = *static_cast<const sensor_msgs_msg_dds__Image_*>(samples[0]);
      if (Status bad = put_mask_image(image, inbox)) inbox.reject(bad->detail);
    }
    dds_return_loan(reader, samples, 1);
    samples[0] = nullptr;
  }
}

/// Listener of the mask reader: how many segmenters are matched.
void on_mask_writers(dds_entity_t, const dds_subscription_matched_status_t status, void* arg) {
  static_cast<MaskInbox*>(arg)->set_publishers(static_cast<int>(status.current_count));
}

Result<dds_entity_t> create_mask_reader(dds_entity_t participant, const std::string& topic_name,
                                        int depth, MaskInbox& inbox) {
  const dds_entity_t topic = dds_create_topic(participant, &sensor_msgs_msg_dds__Image__desc,
                                              topic_name.c_str(), nullptr, nullptr);
  if (topic < 0) return dds_error("dds_create_topic " + topic_name, topic);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, kStreamMaxBlocking);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_listener_t* listener = dds_create_listener(&inbox);
  dds_lset_data_available(listener, on_mask_data);
  dds_lset_subscription_matched(listener, on_mask_writers);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, listener);
  dds_delete_listener(listener);
  dds_delete_qos(qos);
  if (reader < 0) return dds_error("dds_create_reader " + topic_name, reader);
  return reader;
}

Status write(dds_entity_t writer, const void* sample, const char* what) {
  const dds_return_t rc = dds_write(writer, sample);
  if (rc < 0) return dds_error(std::string("dds_write ") + what, rc);
  return std::nullopt;
}

}  // namespace

Status DdsConfig::validate() const {
  auto bad = [](const std::string& what) { return Error{ErrorCode::kInvalidArgument, what}; };
  if (domain_id > kMaxDomainId) {
    return bad("bus.dds.domain_id must be <= " + std::to_string(kMaxDomainId) + ", got " +
               std::to_string(domain_id));
  }
  if (pose_history < 1) {
    return bad("bus.dds.pose_history must be >= 1, got " + std::to_string(pose_history));
  }
  if (snapshot_chunk_gaussians < 1) {
    return bad("bus.dds.snapshot_chunk_gaussians must be >= 1, got " +
               std::to_string(snapshot_chunk_gaussians));
  }
  if (mask_queue < 1) {
    return bad("bus.dds.mask_queue must be >= 1, got " + std::to_string(mask_queue));
  }
  auto text = [](double v) {
    std::ostringstream out;
    out << v;
    return out.str();
  };
  if (!(mask_max_dt_ms > 0.0 && mask_max_dt_ms <= 1000.0)) {
    return bad("bus.dds.mask_max_dt_ms must be in (0, 1000], got " + text(mask_max_dt_ms));
  }
  if (!(mask_wait_ms >= 0.0 && mask_wait_ms <= 10000.0)) {
    return bad("bus.dds.mask_wait_ms must be in [0, 10000], got " + text(mask_wait_ms));
  }
  if (map_frame.empty()) return bad("bus.dds.map_frame must not be empty");
  if (!tf_topic.empty() && camera_frame.empty()) {
    return bad("bus.dds.camera_frame must not be empty when bus.dds.tf_topic is set");
  }
  return std::nullopt;
}

struct DdsBus::Impl {
  DdsConfig config;
  dds_entity_t participant = 0;
  dds_entity_t pose_writer = 0;  // 0: topic off
  dds_entity_t tf_writer = 0;
  dds_entity_t status_writer = 0;
  dds_entity_t points_writer = 0;
  dds_entity_t snapshot_writer = 0;

  std::mutex map_mutex;               // publish_map's state below
  std::vector<uint8_t> cloud_buffer;  // PointCloud2 data, reused
  uint32_t live_chunks = 0;           // snapshot chunk instances written and not disposed

  ~Impl() {
    if (participant > 0) dds_delete(participant);  // deletes its topics and writers
  }

  Status create_writers();
  Status dispose_chunks(uint32_t from, uint32_t to);
};

Status DdsBus::Impl::create_writers() {
  const WriterQos stream{config.pose_reliable, config.pose_history, false};
  const WriterQos status{true, 1, false};
  const WriterQos latched{true, 1, true};
  struct Spec {
    dds_entity_t* writer;
    const dds_topic_descriptor_t* desc;
    const std::string& topic;
    WriterQos qos;
  };
  const Spec specs[] = {
      {&pose_writer, &geometry_msgs_msg_dds__PoseStamped__desc, config.pose_topic, stream},
      {&tf_writer, &tf2_msgs_msg_dds__TFMessage__desc, config.tf_topic, stream},
      {&status_writer, &splatmap_msg_Status_desc, config.status_topic, status},
      {&points_writer, &sensor_msgs_msg_dds__PointCloud2__desc, config.map_points_topic, latched},
      {&snapshot_writer, &splatmap_msg_MapSnapshotChunk_desc, config.snapshot_topic, latched},
  };
  for (const Spec& s : specs) {
    Result<dds_entity_t> w = create_writer(participant, s.desc, s.topic, s.qos);
    if (!w) return w.error();
    *s.writer = *w;
  }
  // The per-frame topics are keyless: their one instance is registered up front and stays, so
  // a write finds it instead of creating and freeing it (three heap blocks) on every sample.
  geometry_msgs_msg_dds__PoseStamped_ pose{};
  tf2_msgs_msg_dds__TFMessage_ tf{};
  const std::pair<dds_entity_t, const void*> streams[] = {{pose_writer, &pose}, {tf_writer, &tf}};
  for (const auto& [writer, sample] : streams) {
    dds_instance_handle_t handle = 0;
    const dds_return_t rc = writer == 0 ? 0 : dds_register_instance(writer, &handle, sample);
    if (rc < 0) return dds_error("dds_register_instance", rc);
  }
  return std::nullopt;
}

Status DdsBus::Impl::dispose_chunks(uint32_t from, uint32_t to) {
  for (uint32_t i = from; i < to; ++i) {
    splatmap_msg_MapSnapshotChunk key{};
    key.chunk_index = i;
    dds_return_t rc = dds_dispose(snapshot_writer, &key);
    if (rc >= 0) rc = dds_unregister_instance(snapshot_writer, &key);
    if (rc < 0) return dds_error("dispose of map snapshot chunk " + std::to_string(i), rc);
  }
  return std::nullopt;
}

Result<std::unique_ptr<DdsBus>> DdsBus::open(const DdsConfig& config, MaskInbox* masks) {
  if (Status bad = config.validate()) return *bad;
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->participant = dds_create_participant(config.domain_id, nullptr, nullptr);
  if (impl->participant < 0) {
    const dds_return_t rc = impl->participant;
    impl->participant = 0;
    return dds_error("dds_create_participant on domain " + std::to_string(config.domain_id) +
                         " (Cyclone DDS logs the cause; check CYCLONEDDS_URI)",
                     rc);
  }
  if (Status bad = impl->create_writers()) return *bad;
  if (masks != nullptr && !config.mask_topic.empty()) {
    Result<dds_entity_t> r =
        create_mask_reader(impl->participant, config.mask_topic, config.mask_queue, *masks);
    if (!r) return r.error();
  }
  return std::unique_ptr<DdsBus>(new DdsBus(std::move(impl)));
}

DdsBus::DdsBus(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DdsBus::~DdsBus() = default;

Status DdsBus::publish_pose(const PoseMessage& pose) {
  const DdsConfig& c = impl_->config;
  if (impl_->pose_writer != 0) {
    const auto msg = to_ros_pose(pose.t_s, pose.T_w_c, c.map_frame);
    if (Status bad = write(impl_->pose_writer, &msg, "pose")) return bad;
  }
  if (impl_->tf_writer != 0) {
    const auto transform = to_ros_transform(pose.t_s, pose.T_w_c, c.map_frame, c.camera_frame);
    const auto msg = to_ros_tf(transform);
    if (Status bad = write(impl_->tf_writer, &msg, "tf")) return bad;
  }
  return std::nullopt;
}

Status DdsBus::publish_status(const StatusMessage& status) {
  if (impl_->status_writer == 0) return std::nullopt;
  const splatmap_msg_Status msg = to_dds_status(status);
  return write(impl_->status_writer, &msg, "status");
}

Status DdsBus::publish_map(const MapMessage& map) {
  SPLATMAP_CHECK(map.map != nullptr, "DdsBus::publish_map: null map");
  Impl& s = *impl_;
  const std::lock_guard<std::mutex> lock(s.map_mutex);
  if (s.points_writer != 0) {
    const auto cloud = to_point_cloud(*map.map, map.t_s, s.config.map_frame, s.cloud_buffer);
    if (Status bad = write(s.points_writer, &cloud, "map points")) return bad;
    dds_wait_for_acks(s.points_writer, kMapAckWait);
  }
  if (s.snapshot_writer == 0) return std::nullopt;
  const auto per_chunk = static_cast<uint32_t>(s.config.snapshot_chunk_gaussians);
  const uint32_t count = snapshot_chunk_count(map.map->size(), per_chunk);
  for (uint32_t i = 0; i < count; ++i) {
    const auto chunk = to_snapshot_chunk(map, s.config.map_frame, per_chunk, i);
    if (Status bad = write(s.snapshot_writer, &chunk, "map snapshot chunk")) return bad;
    dds_wait_for_acks(s.snapshot_writer, kMapAckWait);
    s.live_chunks = std::max(s.live_chunks, i + 1);
  }
  if (Status bad = s.dispose_chunks(count, s.live_chunks)) return bad;
  s.live_chunks = count;
  return std::nullopt;
}

}  // namespace splatmap::bus
