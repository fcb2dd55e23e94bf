// The LCM converters over a real in-process transport (memq://): pose, status and a chunked
// map published, received, decoded and converted back with every field exact; the map
// assembler's rules (any order, new versions, inconsistent chunks).

#include <gtest/gtest.h>

#include <algorithm>
#include <lcm/lcm-cpp.hpp>
#include <vector>

#include "service/bus/lcm_convert.hpp"
#include "tests/lcm/lcm_test_util.hpp"

namespace splatmap {
namespace {

/// Collects every message of one type received on a channel.
template <class Message>
struct Inbox {
  std::vector<Message> messages;
  void on_message(const lcm::ReceiveBuffer*, const std::string&, const Message* msg) {
    messages.push_back(*msg);
  }
};

/// Handles until `inbox` holds `n` messages (bounded: memq delivers on the next handle call).
template <class Message>
void receive(lcm::LCM& bus, Inbox<Message>& inbox, size_t n) {
  for (int i = 0; i < 1000 && inbox.messages.size() < n; ++i) {
    if (bus.handleTimeout(1000) <= 0) break;
  }
  ASSERT_EQ(inbox.messages.size(), n);
}

bus::StatusMessage test_status() {
  bus::StatusMessage s;
  s.t_s = 1305031236.193597;
  s.uptime_s = 12.5;
  s.frame_index = 421;
  s.state = TrackingState::kRecovered;
  s.quality = {0.81, 0.0123, 0.045, 7, 3, 0.5, 0.25};
  s.fps = 29.75;
  s.map_size = 123456;
  s.map_version = 17;
  s.rss_mib = 812.5;
  s.map_cap = 150000, s.compactions = 4, s.throttled = 12;
  s.map_memory = {1 << 20, 2 << 20, 3 << 20, 4 << 20};
  s.masking = {0.125, 0.75, 8, 300, 9, 10};
  s.frames_read = 430, s.frames_skipped = 2, s.frames_dropped = 3, s.keyframes = 40;
  s.keyframes_dropped = 1, s.lost_frames = 5, s.publish_dropped = 6, s.errors = 7;
  s.source = "tum:/data/fr1_desk";
  s.source_state = "streaming";
  return s;
}

TEST(LcmMessages, PoseOverMemqIsExact) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  Inbox<splatmap_lcm::pose_t> inbox;
  bus.subscribe("SPLATMAP_POSE", &Inbox<splatmap_lcm::pose_t>::on_message, &inbox);
  Vector6d xi;
  xi << 0.3, -1.2, 2.5, 0.4, -0.2, 1.1;
  const SE3 T_w_c = SE3::exp(xi);
  const splatmap_lcm::pose_t sent = bus::to_lcm_pose(2.5, T_w_c);
  ASSERT_EQ(bus.publish("SPLATMAP_POSE", &sent), 0);
  receive(bus, inbox, 1);
  const splatmap_lcm::pose_t& got = inbox.messages[0];
  EXPECT_EQ(got.utime, 2500000);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(got.pos[i], T_w_c.translation()[i]);
  EXPECT_EQ(got.orientation[0], T_w_c.rotation().w());
  EXPECT_EQ(got.orientation[1], T_w_c.rotation().x());
  EXPECT_EQ(got.orientation[2], T_w_c.rotation().y());
  EXPECT_EQ(got.orientation[3], T_w_c.rotation().z());
  EXPECT_LT((bus::from_lcm_pose(got).inverse() * T_w_c).log().norm(), 1e-15);
}

TEST(LcmMessages, StatusOverMemqIsExact) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  Inbox<splatmap_lcm::status_t> inbox;
  bus.subscribe("SPLATMAP_STATUS", &Inbox<splatmap_lcm::status_t>::on_message, &inbox);
  const bus::StatusMessage sent = test_status();
  const splatmap_lcm::status_t msg = bus::to_lcm_status(sent);
  ASSERT_EQ(bus.publish("SPLATMAP_STATUS", &msg), 0);
  receive(bus, inbox, 1);
  EXPECT_EQ(inbox.messages[0].utime, 1305031236193597);
  const Result<bus::StatusMessage> got = bus::from_lcm_status(inbox.messages[0]);
  ASSERT_TRUE(got) << got.error().to_string();
  EXPECT_EQ(bus::to_utime(got->t_s), bus::to_utime(sent.t_s));
  EXPECT_EQ(got->uptime_s, sent.uptime_s);
  EXPECT_EQ(got->frame_index, sent.frame_index);
  EXPECT_EQ(got->state, sent.state);
  EXPECT_EQ(got->quality.inlier_ratio, sent.quality.inlier_ratio);
  EXPECT_EQ(got->quality.rms_geo_m, sent.quality.rms_geo_m);
  EXPECT_EQ(got->quality.rms_photo, sent.quality.rms_photo);
  EXPECT_EQ(got->quality.coarse_iterations, sent.quality.coarse_iterations);
  EXPECT_EQ(got->quality.fine_iterations, sent.quality.fine_iterations);
  EXPECT_EQ(got->quality.fine_loss_initial, sent.quality.fine_loss_initial);
  EXPECT_EQ(got->quality.fine_loss_final, sent.quality.fine_loss_final);
  EXPECT_EQ(got->fps, sent.fps);
  EXPECT_EQ(got->map_size, sent.map_size);
  EXPECT_EQ(got->map_version, sent.map_version);
  EXPECT_EQ(got->rss_mib, sent.rss_mib);
  EXPECT_EQ(got->map_cap, sent.map_cap);
  EXPECT_EQ(got->compactions, sent.compactions);
  EXPECT_EQ(got->throttled, sent.throttled);
  EXPECT_EQ(got->map_memory.map_copies, sent.map_memory.map_copies);
  EXPECT_EQ(got->map_memory.optimizer, sent.map_memory.optimizer);
  EXPECT_EQ(got->map_memory.rasterizers, sent.map_memory.rasterizers);
  EXPECT_EQ(got->map_memory.keyframes, sent.map_memory.keyframes);
  EXPECT_EQ(got->masking.masked_fraction, sent.masking.masked_fraction);
  EXPECT_EQ(got->masking.mask_iou, sent.masking.mask_iou);
  EXPECT_EQ(got->masking.prior_failures, sent.masking.prior_failures);
  EXPECT_EQ(got->masking.masks_received, sent.masking.masks_received);
  EXPECT_EQ(got->masking.masks_rejected, sent.masking.masks_rejected);
  EXPECT_EQ(got->masking.breaker_trips, sent.masking.breaker_trips);
  EXPECT_EQ(got->frames_read, sent.frames_read);
  EXPECT_EQ(got->frames_skipped, sent.frames_skipped);
  EXPECT_EQ(got->frames_dropped, sent.frames_dropped);
  EXPECT_EQ(got->keyframes, sent.keyframes);
  EXPECT_EQ(got->keyframes_dropped, sent.keyframes_dropped);
  EXPECT_EQ(got->lost_frames, sent.lost_frames);
  EXPECT_EQ(got->publish_dropped, sent.publish_dropped);
  EXPECT_EQ(got->errors, sent.errors);
  EXPECT_EQ(got->source, sent.source);
  EXPECT_EQ(got->source_state, sent.source_state);
}

TEST(LcmMessages, StatusWithUnknownStateIsAParseError) {
  splatmap_lcm::status_t msg = bus::to_lcm_status(test_status());
  msg.state = 9;
  const Result<bus::StatusMessage> got = bus::from_lcm_status(msg);
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().code, ErrorCode::kParseError);
  EXPECT_NE(got.error().detail.find("state 9"), std::string::npos);
}

TEST(LcmMessages, ChunkedMapOverMemqAssemblesExactly) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  Inbox<splatmap_lcm::map_chunk_t> inbox;
  bus.subscribe("SPLATMAP_MAP", &Inbox<splatmap_lcm::map_chunk_t>::on_message, &inbox);
  const bus::MapMessage sent{42, 3.25, std::make_shared<GaussianMap>(test::test_map(23, 2))};
  const int chunks = bus::map_chunk_count(23, 5);
  ASSERT_EQ(chunks, 5);
  for (int i = chunks - 1; i >= 0; --i) {  // reverse order: the assembler must not care
    const splatmap_lcm::map_chunk_t chunk = bus::to_lcm_map_chunk(sent, i, 5);
    ASSERT_EQ(bus.publish("SPLATMAP_MAP", &chunk), 0);
  }
  receive(bus, inbox, 5);
  EXPECT_EQ(inbox.messages[0].count, 3);  // the last chunk holds the remainder
  bus::LcmMapAssembler assembler;
  for (int i = 0; i < chunks; ++i) {
    const auto got = assembler.add(inbox.messages[i]);
    ASSERT_TRUE(got) << got.error().to_string();
    ASSERT_EQ(got->has_value(), i == chunks - 1) << "chunk " << i;
    if (i < chunks - 1) continue;
    EXPECT_EQ((*got)->version, 42);
    EXPECT_EQ(bus::to_utime((*got)->t_s), 3250000);
    test::expect_same_map(*(*got)->map, *sent.map);
  }
}

TEST(LcmMessages, EmptyMapIsOneChunk) {
  const bus::MapMessage sent{1, 0.0, std::make_shared<GaussianMap>(0)};
  ASSERT_EQ(bus::map_chunk_count(0, 4096), 1);
  bus::LcmMapAssembler assembler;
  const auto got = assembler.add(bus::to_lcm_map_chunk(sent, 0, 4096));
  ASSERT_TRUE(got && got->has_value());
  EXPECT_EQ((*got)->map->size(), 0u);
}

TEST(LcmMessages, NewVersionDropsPartialMap) {
  const bus::MapMessage v1{1, 1.0, std::make_shared<GaussianMap>(test::test_map(10, 0))};
  const bus::MapMessage v2{2, 2.0, std::make_shared<GaussianMap>(test::test_map(4, 1))};
  bus::LcmMapAssembler assembler;
  auto got = assembler.add(bus::to_lcm_map_chunk(v1, 0, 4));
  ASSERT_TRUE(got && !got->has_value());
  got = assembler.add(bus::to_lcm_map_chunk(v2, 1, 2));
  ASSERT_TRUE(got && !got->has_value());
  got = assembler.add(bus::to_lcm_map_chunk(v1, 1, 4));  // v1 is gone: collecting again
  ASSERT_TRUE(got && !got->has_value());
  got = assembler.add(bus::to_lcm_map_chunk(v2, 1, 2));
  ASSERT_TRUE(got && !got->has_value());
  got = assembler.add(bus::to_lcm_map_chunk(v2, 0, 2));
  ASSERT_TRUE(got && got->has_value());
  EXPECT_EQ((*got)->version, 2);
  test::expect_same_map(*(*got)->map, *v2.map);
}

TEST(LcmMessages, InconsistentChunksAreRejected) {
  const bus::MapMessage sent{3, 1.0, std::make_shared<GaussianMap>(test::test_map(10, 1))};
  bus::LcmMapAssembler assembler;
  splatmap_lcm::map_chunk_t bad = bus::to_lcm_map_chunk(sent, 0, 4);
  bad.n_quats -= 4;
  bad.quats.resize(static_cast<size_t>(bad.n_quats));
  auto got = assembler.add(bad);
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().code, ErrorCode::kParseError);
  EXPECT_NE(got.error().detail.find("array lengths"), std::string::npos);
  ASSERT_TRUE(assembler.add(bus::to_lcm_map_chunk(sent, 0, 4)));
  splatmap_lcm::map_chunk_t other = bus::to_lcm_map_chunk(sent, 1, 4);
  other.total_gaussians = 12;
  got = assembler.add(other);
  ASSERT_FALSE(got);
  EXPECT_NE(got.error().detail.find("header disagrees"), std::string::npos);
  splatmap_lcm::map_chunk_t outside = bus::to_lcm_map_chunk(sent, 2, 4);
  outside.chunk_index = 3;
  EXPECT_FALSE(assembler.add(outside));
}

}  // namespace
}  // namespace splatmap
