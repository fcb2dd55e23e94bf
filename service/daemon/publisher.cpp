#include "service/daemon/publisher.hpp"

#include <utility>

#include "core/common/check.hpp"

namespace splatmap {

Publisher::Publisher(std::vector<MessageSink*> sinks, int pose_queue, ErrorCallback on_error)
    : sinks_(std::move(sinks)),
      on_error_(std::move(on_error)),
      fast_(static_cast<size_t>(pose_queue)) {
  SPLATMAP_CHECK(pose_queue >= 1, "Publisher: pose_queue must be >= 1");
  fast_thread_ = std::thread([this] { run_fast(); });
  map_thread_ = std::thread([this] { run_maps(); });
}

Publisher::~Publisher() { stop(); }

void Publisher::pose(const bus::PoseMessage& pose) {
  if (fast_.push_drop_oldest(FastMessage{pose})) dropped_.fetch_add(1);
}

void Publisher::status(const bus::StatusMessage& status) {
  if (fast_.push_drop_oldest(FastMessage{status})) dropped_.fetch_add(1);
}

void Publisher::map(bus::MapMessage map) {
  SPLATMAP_CHECK(map.map != nullptr, "Publisher::map: null map");
  maps_.push_drop_oldest(std::move(map));
}

void Publisher::stop() {
  if (stopped_.exchange(true)) return;
  fast_.close();  // the threads drain what is queued, then end
  maps_.close();
  fast_thread_.join();
  map_thread_.join();
}

void Publisher::run_fast() {
  while (std::optional<FastMessage> message = fast_.pop()) {
    for (MessageSink* sink : sinks_) {
      if (const auto* pose = std::get_if<bus::PoseMessage>(&*message)) {
        report(*sink, sink->publish_pose(*pose));
      } else {
        report(*sink, sink->publish_status(std::get<bus::StatusMessage>(*message)));
      }
    }
  }
}

void Publisher::run_maps() {
  while (std::optional<bus::MapMessage> message = maps_.pop()) {
    for (MessageSink* sink : sinks_) report(*sink, sink->publish_map(*message));
    maps_sent_.fetch_add(1);
  }
}

void Publisher::report(MessageSink& sink, const Status& status) {
  if (!status) return;
  errors_.fetch_add(1);
  if (on_error_) on_error_(sink.name(), *status);
}

}  // namespace splatmap
