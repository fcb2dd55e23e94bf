// Colour/depth pairing by nearest timestamp: jitter, missing frames, unequal rates, restarts,
// bounded queues.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "drivers/camera/frame_pairing.hpp"

namespace splatmap::camera {
namespace {

constexpr double kPeriod = 1.0 / 30.0;
constexpr double kTolerance = 0.015;

/// An image tagged with `id` (1x1 int) at t_s.
StampedImage stamped(double t_s, int id) { return {t_s, cv::Mat(1, 1, CV_32SC1, cv::Scalar(id))}; }

int id_of(const StampedImage& s) { return s.image.at<int>(0, 0); }

std::vector<RgbdPair> drain(FramePairer& pairer) {
  std::vector<RgbdPair> out;
  while (std::optional<RgbdPair> p = pairer.pop()) out.push_back(std::move(*p));
  return out;
}

TEST(FramePairing, InterleavedStreamsWithJitterPairByIndex) {
  const double jitter[] = {0.003, -0.002, 0.0, 0.004, -0.003, 0.001};
  FramePairer pairer(kTolerance);
  std::vector<RgbdPair> pairs;
  for (int i = 0; i < 30; ++i) {
    const double t = 1.0 + i * kPeriod;
    pairer.push_color(stamped(t + jitter[i % 6], i));
    for (RgbdPair& p : drain(pairer)) pairs.push_back(std::move(p));
    pairer.push_depth(stamped(t + 0.005 + jitter[(i + 3) % 6], i));
    for (RgbdPair& p : drain(pairer)) pairs.push_back(std::move(p));
  }
  ASSERT_EQ(pairs.size(), 30u);
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(id_of(pairs[i].color), static_cast<int>(i));
    EXPECT_EQ(id_of(pairs[i].depth), static_cast<int>(i));
    EXPECT_LE(std::abs(pairs[i].color.t_s - pairs[i].depth.t_s), kTolerance);
  }
  EXPECT_EQ(pairer.stats().pairs, 30);
  EXPECT_EQ(pairer.stats().color_dropped, 0);
  EXPECT_EQ(pairer.stats().depth_dropped, 0);
}

TEST(FramePairing, WaitsUntilNoBetterDepthCanArrive) {
  FramePairer pairer(kTolerance);
  pairer.push_color(stamped(1.0, 1));
  pairer.push_depth(stamped(0.995, 10));
  EXPECT_FALSE(pairer.pop().has_value());  // a nearer depth image may still come
  pairer.push_depth(stamped(1.002, 11));
  std::optional<RgbdPair> p = pairer.pop();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(id_of(p->depth), 11);
  EXPECT_EQ(pairer.stats().depth_dropped, 1);
}

TEST(FramePairing, MissingDepthDropsTheColourImage) {
  FramePairer pairer(kTolerance);
  std::vector<RgbdPair> pairs;
  for (int i = 0; i < 10; ++i) {
    pairer.push_color(stamped(i * kPeriod, i));
    if (i != 5) pairer.push_depth(stamped(i * kPeriod + 0.002, i));
    for (RgbdPair& p : drain(pairer)) pairs.push_back(std::move(p));
  }
  ASSERT_EQ(pairs.size(), 9u);
  for (const RgbdPair& p : pairs) {
    EXPECT_NE(id_of(p.color), 5);
    EXPECT_EQ(id_of(p.color), id_of(p.depth));
  }
  EXPECT_EQ(pairer.stats().color_dropped, 1);
  EXPECT_EQ(pairer.stats().depth_dropped, 0);
}

TEST(FramePairing, DepthAtTwiceTheRatePairsWithTheNearest) {
  FramePairer pairer(kTolerance);
  std::vector<RgbdPair> pairs;
  for (int j = 0; j < 40; ++j) {
    // Depth at 60 Hz, 4 ms late; colour at 30 Hz on even depth slots.
    if (j % 2 == 0) pairer.push_color(stamped(j * kPeriod / 2, j / 2));
    pairer.push_depth(stamped(j * kPeriod / 2 + 0.004, j));
    for (RgbdPair& p : drain(pairer)) pairs.push_back(std::move(p));
  }
  ASSERT_EQ(pairs.size(), 20u);
  for (const RgbdPair& p : pairs) EXPECT_EQ(id_of(p.depth), 2 * id_of(p.color));
  EXPECT_EQ(pairer.stats().color_dropped, 0);
  EXPECT_EQ(pairer.stats().depth_dropped, 19);  // odd ones; the last one is still queued
}

TEST(FramePairing, StreamRestartDropsTheOldEpoch) {
  FramePairer pairer(kTolerance);
  for (int i = 0; i < 5; ++i) {
    pairer.push_color(stamped(100.0 + i * kPeriod, i));
    pairer.push_depth(stamped(100.0 + i * kPeriod + 0.001, i));
    drain(pairer);
  }
  EXPECT_EQ(pairer.stats().pairs, 5);
  // The depth stream restarts with a clock near 0 while a colour image of the old epoch waits.
  pairer.push_color(stamped(100.0 + 5 * kPeriod, 5));
  pairer.push_depth(stamped(0.002, 100));
  EXPECT_FALSE(pairer.pop().has_value());
  pairer.push_color(stamped(0.001, 101));  // colour restarts too: the old image is dropped
  std::optional<RgbdPair> p = pairer.pop();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(id_of(p->color), 101);
  EXPECT_EQ(id_of(p->depth), 100);
  EXPECT_EQ(pairer.stats().color_dropped, 1);
}

TEST(FramePairing, ForwardJumpInDepthDoesNotStall) {
  FramePairer pairer(kTolerance);
  for (int i = 0; i < 3; ++i) pairer.push_color(stamped(i * kPeriod, i));
  pairer.push_depth(stamped(5.0, 50));  // depth resumes after a 5 s gap
  EXPECT_FALSE(pairer.pop().has_value());
  EXPECT_EQ(pairer.stats().color_dropped, 3);
  pairer.push_color(stamped(4.999, 3));
  std::optional<RgbdPair> p = pairer.pop();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(id_of(p->color), 3);
}

TEST(FramePairing, QueuesAreBounded) {
  FramePairer pairer(kTolerance, 3);
  for (int i = 0; i < 10; ++i) pairer.push_color(stamped(i * kPeriod, i));
  EXPECT_EQ(pairer.stats().color_dropped, 7);  // only colour 7, 8, 9 kept
  EXPECT_FALSE(pairer.pop().has_value());
  pairer.push_depth(stamped(9 * kPeriod, 9));
  std::optional<RgbdPair> p = pairer.pop();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(id_of(p->color), 9);
  EXPECT_EQ(pairer.stats().color_dropped, 9);
  for (int i = 0; i < 5; ++i) pairer.push_depth(stamped(10 + i * kPeriod, i));
  EXPECT_EQ(pairer.stats().depth_dropped, 2);
}

TEST(FramePairing, ResetForgetsAndCountsQueuedImages) {
  FramePairer pairer(kTolerance);
  pairer.push_color(stamped(1.0, 1));
  pairer.push_color(stamped(1.03, 2));
  pairer.push_depth(stamped(0.9, 3));
  pairer.reset();
  EXPECT_EQ(pairer.stats().color_dropped, 2);
  EXPECT_EQ(pairer.stats().depth_dropped, 1);
  pairer.push_depth(stamped(1.05, 4));
  EXPECT_FALSE(pairer.pop().has_value());
  pairer.push_color(stamped(1.049, 5));
  std::optional<RgbdPair> p = pairer.pop();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(id_of(p->depth), 4);
}

}  // namespace
}  // namespace splatmap::camera
