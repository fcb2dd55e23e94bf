#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "drivers/dataset/paced_source.hpp"

namespace splatmap {
namespace {

using Clock = std::chrono::steady_clock;

// Frames at t = t0 + i * spacing_s; frame `skip_at` (if >= 0) comes back skipped.
class ScriptedSource : public FrameSource {
 public:
  ScriptedSource(int n, double spacing_s, int skip_at = -1)
      : n_(n), spacing_s_(spacing_s), skip_at_(skip_at) {
    info_.name = "scripted";
    info_.num_frames = n;
  }
  ReadResult next(RgbdFrame& frame) override {
    if (i_ >= n_) return counted(ReadResult::end());
    const int i = i_++;
    if (i == skip_at_) return counted(ReadResult::skipped({ErrorCode::kCorruptImage, "scripted"}));
    frame.index = i;
    frame.t_s = kStartS + i * spacing_s_;
    return counted(ReadResult::frame());
  }
  const SourceInfo& info() const override { return info_; }

 private:
  static constexpr double kStartS = 1000.0;  // timestamps need not start at 0
  int n_, i_ = 0;
  double spacing_s_;
  int skip_at_;
  SourceInfo info_;
};

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

TEST(PacedSource, RealTimeDeliversNoFasterThanTimestamps) {
  PacedSource src(std::make_unique<ScriptedSource>(5, 0.1), {.real_time = true});
  RgbdFrame frame;
  const auto start = Clock::now();  // before the first frame, so the bound below is safe
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(src.next(frame).status, ReadStatus::kFrame);
    EXPECT_EQ(frame.index, i);
    EXPECT_GE(seconds_since(start), 0.1 * i);
  }
  EXPECT_EQ(src.next(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(src.stats().frames_delivered, 5);
}

TEST(PacedSource, SpeedFactorScalesTheSpacing) {
  PacedSource src(std::make_unique<ScriptedSource>(3, 0.2), {.real_time = true, .speed = 2.0});
  RgbdFrame frame;
  const auto start = Clock::now();
  while (src.next(frame).status != ReadStatus::kEnd) {
  }
  EXPECT_GE(seconds_since(start), 0.2);  // 0.4 s of data at twice the speed
  EXPECT_EQ(src.stats().frames_delivered, 3);
}

TEST(PacedSource, FastModePassesThroughAndForwardsStats) {
  // Frames 10 s apart: pacing them would take 30 s, passing through takes microseconds.
  constexpr double kSpacingS = 10.0;
  PacedSource src(std::make_unique<ScriptedSource>(4, kSpacingS, 2), {.real_time = false});
  EXPECT_EQ(src.info().name, "scripted");
  EXPECT_EQ(src.info().num_frames, 4);
  RgbdFrame frame;
  const auto start = Clock::now();
  ASSERT_EQ(src.next(frame).status, ReadStatus::kFrame);
  ASSERT_EQ(src.next(frame).status, ReadStatus::kFrame);
  const ReadResult skipped = src.next(frame);
  ASSERT_EQ(skipped.status, ReadStatus::kSkipped);
  EXPECT_EQ(skipped.error->code, ErrorCode::kCorruptImage);
  ASSERT_EQ(src.next(frame).status, ReadStatus::kFrame);
  EXPECT_EQ(frame.index, 3);
  EXPECT_EQ(src.next(frame).status, ReadStatus::kEnd);
  EXPECT_LT(seconds_since(start), kSpacingS);
  EXPECT_EQ(src.stats().frames_delivered, 3);
  EXPECT_EQ(src.stats().frames_skipped, 1);
  EXPECT_EQ(src.stats().skipped(ErrorCode::kCorruptImage), 1);
}

TEST(PacedSource, RejectsNonPositiveSpeed) {
  EXPECT_TRUE(PacingConfig{.speed = 0.0}.validate().has_value());
  EXPECT_TRUE(PacingConfig{.speed = -1.0}.validate().has_value());
  EXPECT_FALSE(PacingConfig{}.validate().has_value());
}

// A service stopping while the source waits an hour for its next frame's time: interrupt()
// ends the wait (kEnd), and every later call ends at once.
TEST(PacedSource, InterruptEndsAWaitForTheNextFrame) {
  PacedSource src(std::make_unique<ScriptedSource>(3, 3600.0), {.real_time = true});
  RgbdFrame frame;
  ASSERT_EQ(src.next(frame).status, ReadStatus::kFrame);  // the first frame does not wait
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    src.interrupt();
  });
  EXPECT_EQ(src.next(frame).status, ReadStatus::kEnd);
  stopper.join();
  EXPECT_EQ(src.next(frame).status, ReadStatus::kEnd);
}

}  // namespace
}  // namespace splatmap
