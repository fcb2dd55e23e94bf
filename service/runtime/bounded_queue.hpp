#pragma once
// A typed, bounded, closable queue for the service's threads (condition variables, no polling).
// push() either waits for room (offline replay: nothing is dropped) or drops the oldest entry
// (live sources: the consumer always gets the latest data) and hands it back to the caller.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>

#include "core/common/check.hpp"

namespace splatmap {

template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {
    SPLATMAP_CHECK(capacity >= 1, "BoundedQueue: capacity must be >= 1");
  }

  /// Waits for room, then appends. Returns false (value not queued) once closed.
  bool push_wait(T value) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    items_.push_back(std::move(value));
    not_empty_.notify_one();
    return true;
  }

  /// Appends without waiting; when full, the oldest entry is removed and returned.
  std::optional<T> push_drop_oldest(T value) {
    std::optional<T> dropped;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (items_.size() >= capacity_) {
      dropped = std::move(items_.front());
      items_.pop_front();
    }
    items_.push_back(std::move(value));
    not_empty_.notify_one();
    return dropped;
  }

  /// Waits for an entry; empty once the queue is closed and drained.
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
    return take(lock);
  }

  /// Returns an entry if one is queued, without waiting.
  std::optional<T> try_pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    return take(lock);
  }

  /// Wakes every waiter; later pushes fail, pops drain what is left.
  void close() {
    const std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  size_t size() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }

 private:
  std::optional<T> take(std::unique_lock<std::mutex>&) {
    if (items_.empty()) return std::nullopt;
    std::optional<T> out = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return out;
  }

  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::deque<T> items_;
  bool closed_ = false;
};

}  // namespace splatmap
