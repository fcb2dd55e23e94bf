#pragma once
// A typed, bounded, closable queue for the service's threads (condition variables, no polling).
// push() either waits for room (offline replay: nothing is dropped) or drops the oldest entry
// (live sources: the consumer always gets the latest data) and hands it back to the caller.
// Entries live in a ring of `capacity` slots made up front, so pushing and popping never
// allocate (the pose path of the publisher runs once per frame).

#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <optional>
#include <vector>

#include "core/common/check.hpp"

namespace splatmap {

template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity), slots_(capacity) {
    SPLATMAP_CHECK(capacity >= 1, "BoundedQueue: capacity must be >= 1");
  }

  /// Waits for room, then appends. Returns false (value not queued) once closed.
  bool push_wait(T value) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || count_ < capacity_; });
    if (closed_) return false;
    append(std::move(value));
    not_empty_.notify_one();
    return true;
  }

  /// Appends without waiting; when full, the oldest entry is removed and returned.
  std::optional<T> push_drop_oldest(T value) {
    std::optional<T> dropped;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (count_ >= capacity_) dropped = pop_front();
    append(std::move(value));
    not_empty_.notify_one();
    return dropped;
  }

  /// Waits for an entry; empty once the queue is closed and drained.
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || count_ > 0; });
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

  /// Closed and empty: pop() would return nothing.
  bool drained() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return closed_ && count_ == 0;
  }

  size_t size() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }

 private:
  std::optional<T> take(std::unique_lock<std::mutex>&) {
    if (count_ == 0) return std::nullopt;
    std::optional<T> out = pop_front();
    not_full_.notify_one();
    return out;
  }
  // Under the lock.
  void append(T value) {
    slots_[(head_ + count_) % capacity_] = std::move(value);
    ++count_;
  }
  std::optional<T> pop_front() {
    std::optional<T> out = std::move(slots_[head_]);
    slots_[head_].reset();
    head_ = (head_ + 1) % capacity_;
    --count_;
    return out;
  }

  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::vector<std::optional<T>> slots_;  // ring: count_ entries from head_
  size_t head_ = 0;
  size_t count_ = 0;
  bool closed_ = false;
};

}  // namespace splatmap
