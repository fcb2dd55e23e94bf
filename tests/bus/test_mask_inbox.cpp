// MaskInbox and BusMaskPrior (masking.semantic bus): matching by capture time, the bounded
// wait, the ring's capacity, and the Image messages that are refused.

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "service/bus/dds_convert.hpp"
#include "service/bus/mask_inbox.hpp"

namespace splatmap {
namespace {

using Clock = std::chrono::steady_clock;

// A 4 x 2 mono8 mask: the left half dynamic (non-zero), rows padded to `step` bytes.
std::vector<uint8_t> left_half(int step) {
  std::vector<uint8_t> data(static_cast<size_t>(step) * 2, 77);  // padding must be ignored
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) data[static_cast<size_t>(y * step + x)] = x < 2 ? 255 : 0;
  }
  return data;
}

cv::Mat unset(int w, int h) { return cv::Mat(h, w, CV_32FC1, cv::Scalar(-1.0f)); }

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

TEST(MaskInbox, MatchesByStampWithinToleranceAndResizesNearest) {
  bus::MaskInbox inbox(4);
  const std::vector<uint8_t> data = left_half(6);
  inbox.put(10.0, 4, 2, 6, data.data());
  cv::Mat out = unset(8, 4);
  ASSERT_TRUE(inbox.take(10.004, 0.005, 0.0, out));
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 8; ++x) EXPECT_EQ(out.at<float>(y, x), x < 4 ? 0.0f : 1.0f) << x;
  }
  cv::Mat miss = unset(8, 4);
  EXPECT_FALSE(inbox.take(10.006, 0.005, 0.0, miss));
  EXPECT_EQ(miss.at<float>(0, 0), -1.0f);  // untouched
  EXPECT_EQ(inbox.received(), 1);
}

TEST(MaskInbox, TakesTheNearestAndForgetsTheOldestBeyondCapacity) {
  bus::MaskInbox inbox(2);
  const std::vector<uint8_t> dynamic(8, 1), fixed(8, 0);
  inbox.put(1.000, 4, 2, 4, dynamic.data());
  inbox.put(1.003, 4, 2, 4, fixed.data());
  cv::Mat out = unset(4, 2);
  ASSERT_TRUE(inbox.take(1.0025, 0.005, 0.0, out));
  EXPECT_EQ(out.at<float>(0, 0), 1.0f);  // 1.003 is nearer than 1.000
  ASSERT_TRUE(inbox.take(0.999, 0.005, 0.0, out));
  EXPECT_EQ(out.at<float>(0, 0), 0.0f);
  inbox.put(2.0, 4, 2, 4, fixed.data());  // capacity 2: 1.000 goes
  ASSERT_TRUE(inbox.take(0.999, 0.005, 0.0, out));
  EXPECT_EQ(out.at<float>(0, 0), 1.0f) << "matched 1.003, the only one left within 5 ms";
  EXPECT_FALSE(inbox.take(0.997, 0.005, 0.0, out));
}

TEST(MaskInbox, WaitsForALateMaskWhileTheSegmenterPublishes) {
  bus::MaskInbox inbox(4);
  const std::vector<uint8_t> dynamic(8, 1);
  inbox.put(1.0, 4, 2, 4, dynamic.data());  // the segmenter is publishing
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    inbox.put(1.033, 4, 2, 4, dynamic.data());
  });
  cv::Mat out = unset(4, 2);
  EXPECT_TRUE(inbox.take(1.033, 0.005, 20.0, out));
  late.join();
  EXPECT_EQ(out.at<float>(0, 0), 0.0f);
}

TEST(MaskInbox, WaitsForTheFirstMaskOfAMatchedSegmenter) {
  bus::MaskInbox inbox(4);
  inbox.set_publishers(1);  // matched, nothing sent yet
  const std::vector<uint8_t> dynamic(8, 1);
  std::thread first([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    inbox.put(1.0, 4, 2, 4, dynamic.data());
  });
  cv::Mat out = unset(4, 2);
  EXPECT_TRUE(inbox.take(1.0, 0.005, 20.0, out));
  first.join();
}

TEST(MaskInbox, DoesNotWaitWhenNoSegmenterPublishesOrItIsPastTheFrame) {
  bus::MaskInbox silent(4);
  cv::Mat out = unset(4, 2);
  Clock::time_point t0 = Clock::now();
  EXPECT_FALSE(silent.take(1.0, 0.005, 20.0, out));
  EXPECT_LT(seconds_since(t0), 5.0) << "waited for a segmenter that never published";

  bus::MaskInbox past(4);
  const std::vector<uint8_t> dynamic(8, 1);
  past.put(2.0, 4, 2, 4, dynamic.data());  // newer than the frame: its mask will not come
  t0 = Clock::now();
  EXPECT_FALSE(past.take(1.0, 0.005, 20.0, out));
  EXPECT_LT(seconds_since(t0), 5.0) << "waited for a mask older than the newest one";
}

TEST(MaskInbox, PriorFailsWithAllStaticWhenNoMaskMatches) {
  bus::MaskInbox inbox(4);
  bus::BusMaskPrior prior(inbox, 0.005, 0.0);
  ProcessedFrame frame;
  frame.t_s = 5.0;
  frame.rgb = cv::Mat(2, 4, CV_32FC3, cv::Scalar::all(0.5));
  cv::Mat mask;
  const Status failed = prior.compute(frame, mask);
  ASSERT_TRUE(failed.has_value());
  EXPECT_NE(failed->detail.find("no mask on the bus"), std::string::npos) << failed->detail;
  ASSERT_EQ(mask.size(), frame.rgb.size());
  EXPECT_EQ(cv::countNonZero(mask != 1.0f), 0);
  const std::vector<uint8_t> data = left_half(4);
  inbox.put(5.001, 4, 2, 4, data.data());
  EXPECT_EQ(prior.compute(frame, mask), std::nullopt);
  EXPECT_EQ(mask.at<float>(1, 0), 0.0f);
  EXPECT_EQ(mask.at<float>(1, 3), 1.0f);
}

sensor_msgs_msg_dds__Image_ image(std::vector<uint8_t>& data, uint32_t w, uint32_t h, uint32_t step,
                                  const char* encoding) {
  sensor_msgs_msg_dds__Image_ msg{};
  msg.header.stamp = bus::to_ros_time(7.25);
  msg.width = w, msg.height = h, msg.step = step;
  msg.encoding = const_cast<char*>(encoding);
  msg.data = {static_cast<uint32_t>(data.size()), static_cast<uint32_t>(data.size()), data.data(),
              false};
  return msg;
}

TEST(MaskInbox, ImageMessagesThatAreNotMasksAreRefused) {
  bus::MaskInbox inbox(4);
  std::vector<uint8_t> data = left_half(6);
  struct Case {
    uint32_t w, h, step;
    const char* encoding;
    const char* says;
  };
  for (const Case& c : {Case{4, 2, 6, "rgb8", "encoding"}, Case{0, 2, 6, "mono8", "size"},
                        Case{9000, 2, 9000, "mono8", "size"}, Case{4, 2, 3, "mono8", "step"},
                        Case{4, 3, 6, "8UC1", "data holds 12 bytes"}}) {
    const Status bad = bus::put_mask_image(image(data, c.w, c.h, c.step, c.encoding), inbox);
    ASSERT_TRUE(bad.has_value()) << c.says;
    EXPECT_NE(bad->detail.find(c.says), std::string::npos) << bad->detail;
  }
  EXPECT_EQ(inbox.received(), 0);
  ASSERT_EQ(bus::put_mask_image(image(data, 4, 2, 6, "mono8"), inbox), std::nullopt);
  cv::Mat out = unset(4, 2);
  ASSERT_TRUE(inbox.take(7.25, 0.001, 0.0, out));
  EXPECT_EQ(out.at<float>(0, 1), 0.0f);
  EXPECT_EQ(out.at<float>(0, 2), 1.0f);
}

}  // namespace
}  // namespace splatmap
