// DDS pose samples: ROS 2 type name, and a write/read through a real Cyclone DDS participant
// configured for loopback only (no multicast, peer 127.0.0.1).

#include <dds/dds.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "service/bus/dds_convert.hpp"

namespace splatmap {
namespace {

constexpr const char* kLoopbackConfig =
    "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" "
    "multicast=\"false\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/>"
    "</Peers></Discovery></Domain></CycloneDDS>";

SE3 test_pose() {
  Vector6d xi;
  xi << -0.7, 0.2, 1.4, -0.3, 0.9, 0.1;
  return SE3::exp(xi);
}

TEST(DdsConvert, RosTypeNameAndTime) {
  EXPECT_STREQ(geometry_msgs_msg_dds__PoseStamped__desc.m_typename,
               "geometry_msgs::msg::dds_::PoseStamped_");
  const auto t = bus::to_ros_time(1305031236.193597);
  EXPECT_EQ(t.sec, 1305031236);
  EXPECT_NEAR(t.nanosec, 193597000u, 500u);  // double precision of the input at 1e9 s
}

TEST(DdsConvert, PoseStampedWriteReadOnLoopback) {
  setenv("CYCLONEDDS_URI", kLoopbackConfig, 1);
  const dds_entity_t participant = dds_create_participant(DDS_DOMAIN_DEFAULT, nullptr, nullptr);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  const dds_entity_t topic = dds_create_topic(
      participant, &geometry_msgs_msg_dds__PoseStamped__desc, "rt/splatmap/pose", nullptr, nullptr);
  ASSERT_GT(topic, 0) << dds_strretcode(topic);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  const dds_entity_t writer = dds_create_writer(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0);
  ASSERT_GT(writer, 0);

  const std::string frame_id = "map";
  const SE3 T_w_c = test_pose();
  const geometry_msgs_msg_dds__PoseStamped_ sent = bus::to_ros_pose(42.5, T_w_c, frame_id);
  ASSERT_EQ(dds_write(writer, &sent), DDS_RETCODE_OK);

  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  int32_t n = 0;
  for (int i = 0; i < 200 && n <= 0; ++i) {  // up to 2 s
    n = dds_take(reader, samples, info, 1, 1);
    if (n <= 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(n, 1);
  ASSERT_TRUE(info[0].valid_data);
  const auto* got = static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(samples[0]);
  EXPECT_STREQ(got->header.frame_id, "map");
  EXPECT_EQ(got->header.stamp.sec, 42);
  EXPECT_EQ(got->header.stamp.nanosec, 500000000u);
  EXPECT_LT((bus::from_ros_pose(*got).inverse() * T_w_c).log().norm(), 1e-12);
  dds_return_loan(reader, samples, n);
  dds_delete(participant);
}

}  // namespace
}  // namespace splatmap
