// DdsBus poses, tf and status over a real Cyclone DDS participant (loopback only), plus its
// configuration checks and start-up failures.

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "service/bus/dds_bus.hpp"
#include "service/bus/dds_convert.hpp"
#include "tests/bus/dds_bus_fixtures.hpp"

namespace splatmap {
namespace {

constexpr uint32_t kDomain = 17;  // topics are also made unique per process (isolated_config)
constexpr double kTimeoutS = 10.0;

SE3 pose_number(int i) {
  Vector6d xi;
  xi << -0.7 + 0.1 * i, 0.2, 1.4 - 0.05 * i, -0.3, 0.9, 0.1 * i;
  return SE3::exp(xi);
}

struct Participant {
  explicit Participant(uint32_t domain) : id(dds_create_participant(domain, nullptr, nullptr)) {}
  ~Participant() {
    if (id > 0) dds_delete(id);
  }
  dds_entity_t id;
};

TEST(DdsBus, TypeNamesAreRos2CompatibleAndKeyless) {
  EXPECT_STREQ(geometry_msgs_msg_dds__PoseStamped__desc.m_typename,
               "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_STREQ(tf2_msgs_msg_dds__TFMessage__desc.m_typename, "tf2_msgs::msg::dds_::TFMessage_");
  EXPECT_STREQ(sensor_msgs_msg_dds__PointCloud2__desc.m_typename,
               "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_STREQ(splatmap_msg_Status_desc.m_typename, "splatmap::msg::Status");
  EXPECT_STREQ(splatmap_msg_MapSnapshotChunk_desc.m_typename, "splatmap::msg::MapSnapshotChunk");
  EXPECT_EQ(geometry_msgs_msg_dds__PoseStamped__desc.m_nkeys, 0u);
  EXPECT_EQ(tf2_msgs_msg_dds__TFMessage__desc.m_nkeys, 0u);
  EXPECT_EQ(sensor_msgs_msg_dds__PointCloud2__desc.m_nkeys, 0u);
  EXPECT_EQ(splatmap_msg_Status_desc.m_nkeys, 0u);
  EXPECT_EQ(splatmap_msg_MapSnapshotChunk_desc.m_nkeys, 1u);  // chunk_index
}

TEST(DdsBus, PoseAndTfArriveWithExactFields) {
  bus::DdsConfig config = test::isolated_config(kDomain);
  config.map_frame = "world";
  config.camera_frame = "cam0";
  Participant client(kDomain);
  ASSERT_GT(client.id, 0) << dds_strretcode(client.id);
  const dds_entity_t pose_reader = test::create_reader(
      client.id, &geometry_msgs_msg_dds__PoseStamped__desc, config.pose_topic, false, 0);
  const dds_entity_t tf_reader =
      test::create_reader(client.id, &tf2_msgs_msg_dds__TFMessage__desc, config.tf_topic, false, 0);
  ASSERT_GT(pose_reader, 0);
  ASSERT_GT(tf_reader, 0);
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.pose_topic, 1, kTimeoutS));
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.tf_topic, 1, kTimeoutS));

  constexpr int kPoses = 5;
  for (int i = 0; i < kPoses; ++i) {
    const bus::PoseMessage pose{i, 100.0 + 0.25 * i, pose_number(i), TrackingState::kTracking};
    ASSERT_EQ((*bus)->publish_pose(pose), std::nullopt);
  }

  int poses = 0;
  ASSERT_TRUE(test::take_until<geometry_msgs_msg_dds__PoseStamped_>(
      pose_reader, kTimeoutS,
      [&](const geometry_msgs_msg_dds__PoseStamped_& m) {
        const SE3 want = pose_number(poses);
        EXPECT_STREQ(m.header.frame_id, "world");
        const auto stamp = bus::to_ros_time(100.0 + 0.25 * poses);
        EXPECT_EQ(m.header.stamp.sec, stamp.sec);
        EXPECT_EQ(m.header.stamp.nanosec, stamp.nanosec);
        EXPECT_EQ(m.pose.position.x, want.translation().x());
        EXPECT_EQ(m.pose.position.y, want.translation().y());
        EXPECT_EQ(m.pose.position.z, want.translation().z());
        EXPECT_EQ(m.pose.orientation.x, want.rotation().x());
        EXPECT_EQ(m.pose.orientation.y, want.rotation().y());
        EXPECT_EQ(m.pose.orientation.z, want.rotation().z());
        EXPECT_EQ(m.pose.orientation.w, want.rotation().w());
        ++poses;
      },
      [&] { return poses == kPoses; }));

  int tfs = 0;
  ASSERT_TRUE(test::take_until<tf2_msgs_msg_dds__TFMessage_>(
      tf_reader, kTimeoutS,
      [&](const tf2_msgs_msg_dds__TFMessage_& m) {
        ASSERT_EQ(m.transforms._length, 1u);
        const auto& t = m.transforms._buffer[0];
        const SE3 want = pose_number(tfs);
        EXPECT_STREQ(t.header.frame_id, "world");
        EXPECT_STREQ(t.child_frame_id, "cam0");
        const auto stamp = bus::to_ros_time(100.0 + 0.25 * tfs);
        EXPECT_EQ(t.header.stamp.sec, stamp.sec);
        EXPECT_EQ(t.header.stamp.nanosec, stamp.nanosec);
        EXPECT_EQ(t.transform.translation.x, want.translation().x());
        EXPECT_EQ(t.transform.translation.y, want.translation().y());
        EXPECT_EQ(t.transform.translation.z, want.translation().z());
        EXPECT_EQ(t.transform.rotation.x, want.rotation().x());
        EXPECT_EQ(t.transform.rotation.y, want.rotation().y());
        EXPECT_EQ(t.transform.rotation.z, want.rotation().z());
        EXPECT_EQ(t.transform.rotation.w, want.rotation().w());
        ++tfs;
      },
      [&] { return tfs == kPoses; }));
}

TEST(DdsBus, StatusArrivesWithEveryField) {
  const bus::DdsConfig config = test::isolated_config(kDomain);
  Participant client(kDomain);
  const dds_entity_t reader =
      test::create_reader(client.id, &splatmap_msg_Status_desc, config.status_topic, false, 0);
  ASSERT_GT(reader, 0);
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.status_topic, 1, kTimeoutS));

  bus::StatusMessage s;
  s.t_s = 1305031236.5;
  s.uptime_s = 12.75;
  s.frame_index = 41;
  s.state = TrackingState::kRecovered;
  s.quality = {0.8125, 0.0125, 0.0625, 7, 3, 0.5, 0.25};
  s.fps = 29.5;
  s.map_size = 123456;
  s.map_version = 9;
  s.rss_mib = 512.5;
  s.map_cap = 100000;
  s.compactions = 3;
  s.throttled = 7;
  s.map_memory = {11, 22, 33, 44};
  s.masking = {0.125, 0.75, 8, 300, 9, 10};
  s.frames_read = 100;
  s.frames_skipped = 2;
  s.frames_dropped = 3;
  s.keyframes = 11;
  s.keyframes_dropped = 1;
  s.lost_frames = 4;
  s.publish_dropped = 5;
  s.errors = 6;
  s.source = "tum:/data/fr1_desk";
  s.source_state = "streaming";
  ASSERT_EQ((*bus)->publish_status(s), std::nullopt);

  std::vector<bus::StatusMessage> got;
  ASSERT_TRUE(test::take_until<splatmap_msg_Status>(
      reader, kTimeoutS,
      [&](const splatmap_msg_Status& m) {
        EXPECT_EQ(m.tracking_state, splatmap_msg_TRACKING_STATE_RECOVERED);
        EXPECT_EQ(m.stamp.sec, 1305031236);
        EXPECT_EQ(m.stamp.nanosec, 500000000u);
        got.push_back(bus::from_dds_status(m));
      },
      [&] { return !got.empty(); }));
  ASSERT_EQ(got.size(), 1u);
  const bus::StatusMessage& r = got[0];
  EXPECT_EQ(r.t_s, s.t_s);
  EXPECT_EQ(r.uptime_s, s.uptime_s);
  EXPECT_EQ(r.frame_index, s.frame_index);
  EXPECT_EQ(r.state, s.state);
  EXPECT_EQ(r.quality.inlier_ratio, s.quality.inlier_ratio);
  EXPECT_EQ(r.quality.rms_geo_m, s.quality.rms_geo_m);
  EXPECT_EQ(r.quality.rms_photo, s.quality.rms_photo);
  EXPECT_EQ(r.quality.coarse_iterations, s.quality.coarse_iterations);
  EXPECT_EQ(r.quality.fine_iterations, s.quality.fine_iterations);
  EXPECT_EQ(r.quality.fine_loss_initial, s.quality.fine_loss_initial);
  EXPECT_EQ(r.quality.fine_loss_final, s.quality.fine_loss_final);
  EXPECT_EQ(r.fps, s.fps);
  EXPECT_EQ(r.map_size, s.map_size);
  EXPECT_EQ(r.map_version, s.map_version);
  EXPECT_EQ(r.rss_mib, s.rss_mib);
  EXPECT_EQ(r.map_cap, s.map_cap);
  EXPECT_EQ(r.compactions, s.compactions);
  EXPECT_EQ(r.throttled, s.throttled);
  EXPECT_EQ(r.map_memory.map_copies, s.map_memory.map_copies);
  EXPECT_EQ(r.map_memory.optimizer, s.map_memory.optimizer);
  EXPECT_EQ(r.map_memory.rasterizers, s.map_memory.rasterizers);
  EXPECT_EQ(r.map_memory.keyframes, s.map_memory.keyframes);
  EXPECT_EQ(r.masking.masked_fraction, s.masking.masked_fraction);
  EXPECT_EQ(r.masking.mask_iou, s.masking.mask_iou);
  EXPECT_EQ(r.masking.prior_failures, s.masking.prior_failures);
  EXPECT_EQ(r.masking.masks_received, s.masking.masks_received);
  EXPECT_EQ(r.masking.masks_rejected, s.masking.masks_rejected);
  EXPECT_EQ(r.masking.breaker_trips, s.masking.breaker_trips);
  EXPECT_EQ(r.frames_read, s.frames_read);
  EXPECT_EQ(r.frames_skipped, s.frames_skipped);
  EXPECT_EQ(r.frames_dropped, s.frames_dropped);
  EXPECT_EQ(r.keyframes, s.keyframes);
  EXPECT_EQ(r.keyframes_dropped, s.keyframes_dropped);
  EXPECT_EQ(r.lost_frames, s.lost_frames);
  EXPECT_EQ(r.publish_dropped, s.publish_dropped);
  EXPECT_EQ(r.errors, s.errors);
  EXPECT_EQ(r.source, s.source);
  EXPECT_EQ(r.source_state, s.source_state);
}

TEST(DdsBus, TopicsSetEmptyAreOff) {
  bus::DdsConfig config = test::isolated_config(kDomain);
  const std::string tf_topic = config.tf_topic;
  config.tf_topic = "";
  config.status_topic = "";
  config.map_points_topic = "";
  config.snapshot_topic = "";
  auto bus = bus::DdsBus::open(config);
  ASSERT_TRUE(bus) << bus.error().to_string();
  EXPECT_EQ((*bus)->publish_pose({1, 2.0, SE3(), TrackingState::kTracking}), std::nullopt);
  EXPECT_EQ((*bus)->publish_status({}), std::nullopt);
  EXPECT_EQ((*bus)->publish_map({1, 2.0, std::make_shared<GaussianMap>()}), std::nullopt);
  // The pose writer exists (0 readers matched); no writer exists on the tf topic.
  EXPECT_TRUE(test::wait_writer_matched(kDomain, config.pose_topic, 0, 0.0));
  EXPECT_FALSE(test::wait_writer_matched(kDomain, tf_topic, 0, 0.0));
}

TEST(DdsConfig, ValidateNamesTheField) {
  EXPECT_EQ(bus::DdsConfig{}.validate(), std::nullopt);
  auto message = [](auto change) {
    bus::DdsConfig c;
    change(c);
    const Status s = c.validate();
    return s ? s->detail : std::string("(valid)");
  };
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.pose_history = 0; }),
            "bus.dds.pose_history must be >= 1, got 0");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.snapshot_chunk_gaussians = -5; }),
            "bus.dds.snapshot_chunk_gaussians must be >= 1, got -5");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.domain_id = 300; }),
            "bus.dds.domain_id must be <= 232, got 300");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.map_frame = ""; }),
            "bus.dds.map_frame must not be empty");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.mask_queue = 0; }),
            "bus.dds.mask_queue must be >= 1, got 0");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.mask_max_dt_ms = 0.0; }),
            "bus.dds.mask_max_dt_ms must be in (0, 1000], got 0");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.mask_wait_ms = -1.0; }),
            "bus.dds.mask_wait_ms must be in [0, 10000], got -1");
  EXPECT_EQ(message([](bus::DdsConfig& c) { c.camera_frame = ""; }),
            "bus.dds.camera_frame must not be empty when bus.dds.tf_topic is set");
  EXPECT_EQ(message([](bus::DdsConfig& c) {
              c.camera_frame = "";
              c.tf_topic = "";
            }),
            "(valid)");
}

TEST(DdsBus, OpenWithBadDomainFailsWithMessage) {
  bus::DdsConfig config = test::isolated_config(kDomain);
  config.domain_id = 300;
  auto bus = bus::DdsBus::open(config);
  ASSERT_FALSE(bus);
  EXPECT_EQ(bus.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bus.error().detail.find("bus.dds.domain_id"), std::string::npos);
}

TEST(DdsBus, OpenFailureCarriesCycloneError) {
  bus::DdsConfig config = test::isolated_config(kDomain);
  // An interface that does not exist: Cyclone refuses to create the domain.
  setenv("CYCLONEDDS_URI",
         "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface "
         "name=\"splatmap_no_such_if\"/></Interfaces></General></Domain></CycloneDDS>",
         1);
  auto bus = bus::DdsBus::open(config);
  test::use_loopback_dds();
  ASSERT_FALSE(bus);
  EXPECT_EQ(bus.error().code, ErrorCode::kIoError);
  EXPECT_NE(bus.error().detail.find("dds_create_participant on domain 17"), std::string::npos)
      << bus.error().detail;
  EXPECT_NE(bus.error().detail.find("Error"), std::string::npos) << bus.error().detail;
  // The process can open a bus again with a good configuration.
  EXPECT_TRUE(bus::DdsBus::open(test::isolated_config(kDomain)));
}

}  // namespace
}  // namespace splatmap

namespace splatmap {
namespace {

// masking.semantic bus: a segmenter's sensor_msgs/Image on the mask topic reaches the inbox;
// a message that is not a mask is counted, not stored.
TEST(DdsBus, MaskReaderFillsTheInboxAndRefusesNonMasks) {
  bus::DdsConfig config = test::isolated_config(kDomain);
  config.mask_topic += "_" + std::to_string(getpid());
  bus::MaskInbox inbox(4);
  auto bus = bus::DdsBus::open(config, &inbox);
  ASSERT_TRUE(bus) << bus.error().to_string();

  Participant segmenter(kDomain);
  ASSERT_GT(segmenter.id, 0);
  const dds_entity_t topic = dds_create_topic(segmenter.id, &sensor_msgs_msg_dds__Image__desc,
                                              config.mask_topic.c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  const dds_entity_t writer = dds_create_writer(segmenter.id, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(writer, 0);
  ASSERT_TRUE(test::wait_writer_matched(kDomain, config.mask_topic, 1, kTimeoutS));

  std::vector<uint8_t> data(16 * 8, 0);
  for (int y = 0; y < 8; ++y) data[static_cast<size_t>(y * 16 + 3)] = 255;  // column 3 dynamic
  sensor_msgs_msg_dds__Image_ msg{};
  msg.header.stamp = bus::to_ros_time(1305031236.5);
  msg.header.frame_id = const_cast<char*>("camera");
  msg.width = 16, msg.height = 8, msg.step = 16;
  msg.encoding = const_cast<char*>("rgb8");  // refused
  msg.data = {static_cast<uint32_t>(data.size()), static_cast<uint32_t>(data.size()), data.data(),
              false};
  ASSERT_GE(dds_write(writer, &msg), 0);
  msg.encoding = const_cast<char*>("mono8");
  ASSERT_GE(dds_write(writer, &msg), 0);

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((inbox.received() < 1 || inbox.rejected() < 1) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(inbox.received(), 1);
  EXPECT_EQ(inbox.rejected(), 1);
  EXPECT_NE(inbox.first_rejection().find("encoding must be mono8"), std::string::npos)
      << inbox.first_rejection();
  cv::Mat out(8, 16, CV_32FC1, cv::Scalar(-1.0f));
  ASSERT_TRUE(inbox.take(1305031236.5, 0.001, 0.0, out));
  EXPECT_EQ(out.at<float>(5, 3), 0.0f);
  EXPECT_EQ(out.at<float>(5, 4), 1.0f);
}

}  // namespace
}  // namespace splatmap
