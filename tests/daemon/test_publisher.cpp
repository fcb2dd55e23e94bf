// The daemon's publisher: tracking only enqueues (a stalled bus never blocks it), the oldest
// pose is dropped and counted when the queue is full, only the newest map waits, failed sends
// are counted and reported, and stop() sends what is queued.

#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "service/daemon/publisher.hpp"

namespace splatmap {
namespace {

/// A sink that records what it is sent and can be held (as a bus that stalls).
class RecordingSink : public MessageSink {
 public:
  std::string_view name() const override { return "recording"; }
  Status publish_pose(const bus::PoseMessage& m) override {
    wait_while_held();
    const std::lock_guard<std::mutex> lock(mutex_);
    poses.push_back(m.frame_index);
    return fail_poses ? Status(Error{ErrorCode::kIoError, "send failed"}) : std::nullopt;
  }
  Status publish_status(const bus::StatusMessage& m) override {
    wait_while_held();
    const std::lock_guard<std::mutex> lock(mutex_);
    statuses.push_back(m.frame_index);
    return std::nullopt;
  }
  Status publish_map(const bus::MapMessage& m) override {
    wait_while_held();
    const std::lock_guard<std::mutex> lock(mutex_);
    maps.push_back(m.version);
    return std::nullopt;
  }
  void hold(bool on) {
    const std::lock_guard<std::mutex> lock(mutex_);
    held_ = on;
    cv_.notify_all();
  }
  /// Blocks until a send is waiting in wait_while_held (the publisher thread is inside a send).
  void wait_until_blocked() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return blocked_ > 0; });
  }

  size_t pose_count() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return poses.size();
  }

  std::vector<int64_t> poses, statuses, maps;
  bool fail_poses = false;

 private:
  void wait_while_held() {
    std::unique_lock<std::mutex> lock(mutex_);
    ++blocked_;
    cv_.notify_all();
    cv_.wait(lock, [&] { return !held_; });
    --blocked_;
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  bool held_ = false;
  int blocked_ = 0;
};

bus::PoseMessage pose(int64_t i) { return bus::PoseMessage{i, 0.1 * i, SE3::identity(), {}}; }

TEST(Publisher, StalledBusDropsOldestPosesWithoutBlockingTheCaller) {
  RecordingSink sink;
  sink.hold(true);
  Publisher publisher({&sink}, 4, {});
  publisher.pose(pose(0));
  sink.wait_until_blocked();  // pose 0 is being sent; the queue is empty
  for (int64_t i = 1; i <= 100; ++i) publisher.pose(pose(i));  // returns at once
  EXPECT_EQ(publisher.dropped(), 96);                          // 1..96 dropped; 97..100 wait
  sink.hold(false);
  publisher.stop();
  EXPECT_EQ(sink.poses, (std::vector<int64_t>{0, 97, 98, 99, 100}));
}

TEST(Publisher, OnlyTheNewestMapWaits) {
  RecordingSink sink;
  sink.hold(true);
  Publisher publisher({&sink}, 4, {});
  auto map = std::make_shared<const GaussianMap>();
  publisher.map({1, 0.0, map});
  sink.wait_until_blocked();
  for (int64_t v = 2; v <= 5; ++v) publisher.map({v, 0.0, map});
  publisher.pose(pose(7));  // poses do not wait behind a map
  sink.hold(false);
  publisher.stop();
  EXPECT_EQ(sink.maps, (std::vector<int64_t>{1, 5}));
  EXPECT_EQ(sink.poses, (std::vector<int64_t>{7}));
  EXPECT_EQ(publisher.dropped(), 0);
  EXPECT_EQ(publisher.maps_sent(), 2);
}

TEST(Publisher, PosesAreNotDelayedByAMapBeingSent) {
  RecordingSink map_sink;  // holds maps only: a second sink object receives the fast lane
  RecordingSink fast_sink;
  struct MapOnly : MessageSink {
    RecordingSink& s;
    explicit MapOnly(RecordingSink& r) : s(r) {}
    std::string_view name() const override { return "maps"; }
    Status publish_pose(const bus::PoseMessage&) override { return std::nullopt; }
    Status publish_status(const bus::StatusMessage&) override { return std::nullopt; }
    Status publish_map(const bus::MapMessage& m) override { return s.publish_map(m); }
  } slow_maps(map_sink);
  map_sink.hold(true);
  Publisher publisher({&slow_maps, &fast_sink}, 8, {});
  publisher.map({1, 0.0, std::make_shared<const GaussianMap>()});
  map_sink.wait_until_blocked();  // the map thread is stuck in a send
  for (int64_t i = 0; i < 5; ++i) publisher.pose(pose(i));
  publisher.status({});
  // The fast lane delivers while the map send is still blocked.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (fast_sink.pose_count() < 5 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(fast_sink.pose_count(), 5u) << "poses waited for the map send";
  map_sink.hold(false);
  publisher.stop();
  EXPECT_EQ(fast_sink.statuses.size(), 1u);
}

TEST(Publisher, FailedSendsAreCountedAndReported) {
  RecordingSink sink;
  sink.fail_poses = true;
  int reported = 0;
  {
    Publisher publisher({&sink}, 16, [&](std::string_view name, const Error& e) {
      EXPECT_EQ(name, "recording");
      EXPECT_EQ(e.code, ErrorCode::kIoError);
      ++reported;
    });
    for (int64_t i = 0; i < 3; ++i) publisher.pose(pose(i));
    publisher.stop();
    EXPECT_EQ(publisher.errors(), 3);
  }
  EXPECT_EQ(reported, 3);
}

TEST(Publisher, RunsWithNoSinks) {
  Publisher publisher({}, 2, {});
  for (int64_t i = 0; i < 10; ++i) publisher.pose(pose(i));
  publisher.stop();
  EXPECT_EQ(publisher.errors(), 0);
}

}  // namespace
}  // namespace splatmap
