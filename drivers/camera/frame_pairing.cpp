#include "drivers/camera/frame_pairing.hpp"

#include <cmath>
#include <utility>

#include "core/common/check.hpp"

namespace splatmap::camera {
namespace {

/// Appends `image`; a timestamp before the newest one means the stream restarted, so the older
/// images (another epoch) are dropped. Keeps at most `max_queue` images (drops the oldest).
void push_bounded(std::deque<StampedImage>& queue, StampedImage image, size_t max_queue,
                  int64_t& dropped) {
  if (!queue.empty() && image.t_s < queue.back().t_s) {
    dropped += static_cast<int64_t>(queue.size());
    queue.clear();
  }
  queue.push_back(std::move(image));
  while (queue.size() > max_queue) {
    queue.pop_front();
    ++dropped;
  }
}

}  // namespace

FramePairer::FramePairer(double tolerance_s, int max_queue)
    : tolerance_s_(tolerance_s), max_queue_(static_cast<size_t>(max_queue)) {
  SPLATMAP_CHECK(std::isfinite(tolerance_s) && tolerance_s > 0.0, "tolerance_s must be > 0");
  SPLATMAP_CHECK(max_queue >= 1, "max_queue must be >= 1");
}

void FramePairer::push_color(StampedImage image) {
  push_bounded(color_, std::move(image), max_queue_, stats_.color_dropped);
}

void FramePairer::push_depth(StampedImage image) {
  push_bounded(depth_, std::move(image), max_queue_, stats_.depth_dropped);
}

std::optional<RgbdPair> FramePairer::pop() {
  while (!color_.empty()) {
    const double t_color = color_.front().t_s;
    // Decided once the depth stream reached t_color: later depth images are only farther away.
    if (depth_.empty() || depth_.back().t_s < t_color) return std::nullopt;
    size_t best = 0;
    for (size_t i = 1; i < depth_.size(); ++i) {
      if (std::abs(depth_[i].t_s - t_color) < std::abs(depth_[best].t_s - t_color)) best = i;
    }
    if (std::abs(depth_[best].t_s - t_color) <= tolerance_s_) {
      // Depth images before the partner are farther from every later colour image too.
      stats_.depth_dropped += static_cast<int64_t>(best);
      depth_.erase(depth_.begin(), depth_.begin() + static_cast<std::ptrdiff_t>(best));
      RgbdPair pair{std::move(color_.front()), std::move(depth_.front())};
      color_.pop_front();
      depth_.pop_front();
      ++stats_.pairs;
      return pair;
    }
    color_.pop_front();
    ++stats_.color_dropped;
    // Depth older than t_color - tolerance cannot pair with any later colour image.
    while (!depth_.empty() && depth_.front().t_s < t_color - tolerance_s_) {
      depth_.pop_front();
      ++stats_.depth_dropped;
    }
  }
  return std::nullopt;
}

void FramePairer::reset() {
  stats_.color_dropped += static_cast<int64_t>(color_.size());
  stats_.depth_dropped += static_cast<int64_t>(depth_.size());
  color_.clear();
  depth_.clear();
}

}  // namespace splatmap::camera
