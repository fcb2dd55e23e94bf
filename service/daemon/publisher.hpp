#pragma once
// Publishing off the tracking thread. Poses and status messages go through a bounded
// drop-oldest queue to one publisher thread; maps go to a one-slot mailbox (only the newest
// waits) served by a second thread, so serialising a large map never delays a pose. Tracking
// only ever enqueues: it never waits for a bus. Drops and send errors are counted.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string_view>
#include <thread>
#include <variant>
#include <vector>

#include "core/common/status.hpp"
#include "service/bus/bus_messages.hpp"
#include "service/runtime/bounded_queue.hpp"

namespace splatmap {

/// One bus as the publisher sees it (DdsBus and LcmBus through BusSink below).
class MessageSink {
 public:
  virtual ~MessageSink() = default;
  virtual std::string_view name() const = 0;
  virtual Status publish_pose(const bus::PoseMessage& pose) = 0;
  virtual Status publish_status(const bus::StatusMessage& status) = 0;
  virtual Status publish_map(const bus::MapMessage& map) = 0;
};

/// Adapts a bus class with publish_pose/publish_status/publish_map to MessageSink.
template <class Bus>
class BusSink : public MessageSink {
 public:
  BusSink(std::string_view name, Bus& bus) : name_(name), bus_(bus) {}
  std::string_view name() const override { return name_; }
  Status publish_pose(const bus::PoseMessage& m) override { return bus_.publish_pose(m); }
  Status publish_status(const bus::StatusMessage& m) override { return bus_.publish_status(m); }
  Status publish_map(const bus::MapMessage& m) override { return bus_.publish_map(m); }

 private:
  std::string_view name_;
  Bus& bus_;
};

class Publisher {
 public:
  /// Called on a publisher thread for every failed send (the daemon logs and counts it).
  using ErrorCallback = std::function<void(std::string_view sink, const Error& error)>;

  /// `sinks` must outlive the publisher; an empty list is fine (nothing is sent).
  Publisher(std::vector<MessageSink*> sinks, int pose_queue, ErrorCallback on_error);
  /// Sends what is still queued, then joins the threads.
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// Never waits: when the queue is full the oldest message is dropped and counted.
  void pose(const bus::PoseMessage& pose);
  void status(const bus::StatusMessage& status);
  /// Replaces a map still waiting to be sent (not counted as a drop: only the newest matters).
  void map(bus::MapMessage map);

  /// Sends what is queued and stops the threads (idempotent; later calls are ignored).
  void stop();

  int64_t dropped() const { return dropped_.load(); }  ///< poses/status dropped (queue full)
  int64_t errors() const { return errors_.load(); }    ///< failed sends, all sinks
  int64_t maps_sent() const { return maps_sent_.load(); }

 private:
  using FastMessage = std::variant<bus::PoseMessage, bus::StatusMessage>;
  void run_fast();
  void run_maps();
  void report(MessageSink& sink, const Status& status);

  std::vector<MessageSink*> sinks_;
  ErrorCallback on_error_;
  BoundedQueue<FastMessage> fast_;
  BoundedQueue<bus::MapMessage> maps_{1};
  std::atomic<int64_t> dropped_{0};
  std::atomic<int64_t> errors_{0};
  std::atomic<int64_t> maps_sent_{0};
  std::atomic<bool> stopped_{false};
  std::thread fast_thread_;
  std::thread map_thread_;
};

}  // namespace splatmap
