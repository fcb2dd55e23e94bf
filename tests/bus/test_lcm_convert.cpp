// LCM pose messages: layout compatible with bot_core.pose_t, and a round trip through a real
// in-process LCM transport (memq://).

#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include "bot_core/pose_t.hpp"
#include "service/bus/lcm_convert.hpp"

namespace splatmap {
namespace {

SE3 test_pose() {
  Vector6d xi;
  xi << 0.3, -1.2, 2.5, 0.4, -0.2, 1.1;
  return SE3::exp(xi);
}

TEST(LcmConvert, PoseTypeIsWireCompatibleWithBotCore) {
  EXPECT_EQ(splatmap_lcm::pose_t::getHash(), bot_core::pose_t::getHash());
  const splatmap_lcm::pose_t ours = bus::to_lcm_pose(12.345678, test_pose());
  std::vector<uint8_t> buf(static_cast<size_t>(ours.getEncodedSize()));
  ASSERT_EQ(ours.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  bot_core::pose_t theirs;
  ASSERT_EQ(theirs.decode(buf.data(), 0, static_cast<int>(buf.size())),
            static_cast<int>(buf.size()));
  EXPECT_EQ(theirs.utime, 12345678);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(theirs.pos[i], ours.pos[i]);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(theirs.orientation[i], ours.orientation[i]);
}

struct PoseReceiver {
  int count = 0;
  splatmap_lcm::pose_t last;
  void on_pose(const lcm::ReceiveBuffer*, const std::string& channel,
               const splatmap_lcm::pose_t* msg) {
    EXPECT_EQ(channel, "SPLATMAP_POSE");
    last = *msg;
    ++count;
  }
};

TEST(LcmConvert, PoseRoundTripOverMemq) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  PoseReceiver receiver;
  bus.subscribe("SPLATMAP_POSE", &PoseReceiver::on_pose, &receiver);
  const SE3 T_w_c = test_pose();
  const splatmap_lcm::pose_t sent = bus::to_lcm_pose(1305031236.193597, T_w_c);
  ASSERT_EQ(bus.publish("SPLATMAP_POSE", &sent), 0);
  ASSERT_EQ(bus.handleTimeout(1000), 1);
  ASSERT_EQ(receiver.count, 1);
  EXPECT_EQ(receiver.last.utime, bus::to_utime(1305031236.193597));
  const SE3 back = bus::from_lcm_pose(receiver.last);
  EXPECT_LT((back.inverse() * T_w_c).log().norm(), 1e-12);
}

TEST(LcmConvert, UtimeRounds) {
  EXPECT_EQ(bus::to_utime(1.0000004), 1000000);
  EXPECT_EQ(bus::to_utime(1.0000006), 1000001);
}

}  // namespace
}  // namespace splatmap
