// LCM pose messages: layout compatible with bot_core.pose_t, and a round trip through a real
// in-process LCM transport (memq://); rgbd_frame_t decoding of corrupt array lengths.

#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>
#include <utility>
#include <vector>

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

// Found by fuzzing (tests/fuzz/fuzz_lcm.cpp): lcm-gen's decoder sizes each array from its
// length field before checking the bytes, so a corrupt length allocated up to 2 GiB (or threw).
// decode_lcm_frame checks the lengths first; overwriting each one here also pins the offsets
// it assumes to lcm-gen's layout.
TEST(LcmConvert, FrameLengthsAreCheckedBeforeDecoding) {
  RgbdFrame f;
  f.t_s = 2.5;
  f.rgb = cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  f.depth_m = cv::Mat(3, 4, CV_32FC1, cv::Scalar(1.25f));
  f.mask = cv::Mat(3, 4, CV_8UC1, cv::Scalar(0));
  f.no_data = cv::Mat(3, 4, CV_8UC1, cv::Scalar(0));
  f.camera = PinholeCamera{3.0, 3.0, 1.5, 1.0, 4, 3, {}};
  auto msg = bus::to_lcm_frame(f);
  ASSERT_TRUE(msg) << msg.error().to_string();
  std::vector<uint8_t> bytes(static_cast<size_t>(msg->getEncodedSize()));
  ASSERT_EQ(msg->encode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  splatmap_lcm::rgbd_frame_t got;
  ASSERT_EQ(bus::decode_lcm_frame(bytes.data(), static_cast<int>(bytes.size()), got), std::nullopt);
  EXPECT_EQ(got.rgb, msg->rgb);
  EXPECT_EQ(got.mask, msg->mask);
  EXPECT_EQ(got.no_data, msg->no_data);

  const int rgb_at = 112, depth_at = rgb_at + 4 + 36, mask_at = depth_at + 4 + 48;
  const int no_data_at = mask_at + 4 + 12;
  for (const auto& [at, name] :
       {std::pair{rgb_at, "rgb_size"}, std::pair{depth_at, "depth_size"},
        std::pair{mask_at, "mask_size"}, std::pair{no_data_at, "no_data_size"}}) {
    for (const uint32_t value : {0x7fffffffu, 0xfffffffbu}) {
      std::vector<uint8_t> bad = bytes;
      for (int b = 0; b < 4; ++b) bad[static_cast<size_t>(at + b)] = (value >> (24 - 8 * b)) & 0xff;
      const Status s = bus::decode_lcm_frame(bad.data(), static_cast<int>(bad.size()), got);
      ASSERT_TRUE(s.has_value()) << name;
      EXPECT_EQ(s->code, ErrorCode::kParseError);
      EXPECT_NE(
          s->detail.find(std::string(name) + " " + std::to_string(static_cast<int32_t>(value))),
          std::string::npos)
          << s->detail;
    }
  }
  const Status cut = bus::decode_lcm_frame(bytes.data(), static_cast<int>(bytes.size()) - 1, got);
  ASSERT_TRUE(cut.has_value());
  EXPECT_EQ(cut->code, ErrorCode::kParseError);
  // Another version of the type (its hash differs): named as such, not as a size mismatch.
  std::vector<uint8_t> other = bytes;
  other[7] ^= 1;
  const Status old = bus::decode_lcm_frame(other.data(), static_cast<int>(other.size()), got);
  ASSERT_TRUE(old.has_value());
  EXPECT_NE(old->detail.find("type hash"), std::string::npos) << old->detail;
}

// The border undistortion leaves (RgbdFrame::no_data) survives the log, so a recorded TUM
// source replays with the same pixels left out of tracking, mapping and scoring.
TEST(LcmConvert, FrameRoundTripKeepsNoDataAndMask) {
  RgbdFrame f;
  f.index = 7;
  f.t_s = 1.5;
  f.rgb = cv::Mat(3, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  f.depth_m = cv::Mat(3, 4, CV_32FC1, cv::Scalar(2.0f));
  f.mask = cv::Mat(3, 4, CV_8UC1, cv::Scalar(0));
  f.mask.at<uint8_t>(1, 2) = 255;
  f.no_data = cv::Mat(3, 4, CV_8UC1, cv::Scalar(0));
  f.no_data.row(0).setTo(255);
  f.camera = PinholeCamera{3.0, 3.0, 1.5, 1.0, 4, 3, {}};
  for (const bool with_no_data : {true, false}) {
    if (!with_no_data) f.no_data.release();
    auto msg = bus::to_lcm_frame(f);
    ASSERT_TRUE(msg) << msg.error().to_string();
    RgbdFrame back;
    ASSERT_EQ(bus::from_lcm_frame(*msg, back), std::nullopt);
    ASSERT_EQ(back.no_data.empty(), !with_no_data);
    if (with_no_data) {
      EXPECT_EQ(cv::countNonZero(back.no_data != f.no_data), 0);
    }
    EXPECT_EQ(cv::countNonZero(back.mask != f.mask), 0);
    EXPECT_EQ(back.index, 7);
  }
  auto msg = bus::to_lcm_frame(f);
  ASSERT_TRUE(msg);
  msg->no_data.assign(5, 0);
  msg->no_data_size = 5;
  RgbdFrame back;
  const Status s = bus::from_lcm_frame(*msg, back);
  ASSERT_TRUE(s.has_value());
  EXPECT_NE(s->detail.find("no_data"), std::string::npos) << s->detail;
}

// Found by fuzzing (fuzz_lcm): lcm-gen's status_t decoder assigns `length - 1` bytes of each
// string unchecked when the length is <= 0; INT32_MIN wraps to a 2 GiB read past the buffer.
TEST(LcmConvert, StatusStringLengthsAreCheckedBeforeDecoding) {
  bus::StatusMessage status;
  status.source = "synthetic";
  status.source_state = "streaming";
  const splatmap_lcm::status_t msg = bus::to_lcm_status(status);
  std::vector<uint8_t> bytes(static_cast<size_t>(msg.getEncodedSize()));
  ASSERT_EQ(msg.encode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  splatmap_lcm::status_t got;
  ASSERT_EQ(bus::decode_lcm_status(bytes.data(), static_cast<int>(bytes.size()), got),
            std::nullopt);
  EXPECT_EQ(got.source, "synthetic");
  EXPECT_EQ(got.source_state, "streaming");
  const int source_at = static_cast<int>(bytes.size()) - (4 + 10) - (4 + 10);
  const int state_at = source_at + 4 + 10;
  for (const auto& [at, name] :
       {std::pair{source_at, "source"}, std::pair{state_at, "source_state"}}) {
    for (const uint32_t value : {0x80000000u, 0u, 0xffffffffu, 0x7fffffffu}) {
      std::vector<uint8_t> bad = bytes;
      for (int b = 0; b < 4; ++b) bad[static_cast<size_t>(at + b)] = (value >> (24 - 8 * b)) & 0xff;
      const Status s = bus::decode_lcm_status(bad.data(), static_cast<int>(bad.size()), got);
      ASSERT_TRUE(s.has_value()) << name << " " << value;
      EXPECT_EQ(s->code, ErrorCode::kParseError);
      EXPECT_NE(s->detail.find(std::string(name) + " length"), std::string::npos) << s->detail;
    }
  }
}

}  // namespace
}  // namespace splatmap
