#include "core/masking/keyframe_history.hpp"

#include <algorithm>
#include <numeric>
#include <opencv2/imgproc.hpp>  // cvtColor

#include "core/common/check.hpp"

namespace splatmap {

KeyframeHistory::KeyframeHistory(int capacity, uint32_t seed) : capacity_(capacity), rng_(seed) {
  SPLATMAP_CHECK(capacity >= 0, "KeyframeHistory: capacity < 0");
  entries_.reserve(static_cast<size_t>(capacity));
}

void KeyframeHistory::offer(int64_t id, const ProcessedFrame& frame, const SE3& T_w_c,
                            const cv::Mat& back_mask) {
  if (capacity_ == 0) return;
  ++offered_;
  if (static_cast<int>(entries_.size()) < capacity_) {
    entries_.emplace_back();
    store(entries_.back(), id, frame, T_w_c, back_mask);
    return;
  }
  // Reservoir sampling: the offered_-th keyframe replaces a random entry with p = capacity/offered.
  std::uniform_int_distribution<int64_t> pick(0, offered_ - 1);
  const int64_t slot = pick(rng_);
  if (slot < capacity_) store(entries_[static_cast<size_t>(slot)], id, frame, T_w_c, back_mask);
}

void KeyframeHistory::store(Entry& e, int64_t id, const ProcessedFrame& frame, const SE3& T_w_c,
                            const cv::Mat& back_mask) const {
  SPLATMAP_CHECK(back_mask.type() == CV_32FC1 && back_mask.size() == frame.rgb.size(),
                 "KeyframeHistory: mask differs from the frame");
  e.id = id;
  e.T_w_c = T_w_c;
  e.camera = frame.camera;
  frame.rgb.convertTo(e.rgb, CV_8UC3, 255.0);
  frame.depth_m.convertTo(e.depth, CV_16UC1, 1000.0);  // saturates beyond 65.5 m
  back_mask.convertTo(e.mask, CV_8UC1);
}

void KeyframeHistory::clear() {
  entries_.clear();
  offered_ = 0;
}

int64_t KeyframeHistory::bytes() const {
  int64_t b = 0;
  for (const Entry& e : entries_) {
    for (const cv::Mat* m : {&e.rgb, &e.depth, &e.mask}) {
      b += static_cast<int64_t>(m->total() * m->elemSize());
    }
  }
  return b;
}

void KeyframeHistory::load(size_t i, ProcessedFrame& out, SE3* T_w_c) const {
  SPLATMAP_CHECK(i < entries_.size(), "KeyframeHistory::load: index out of range");
  const Entry& e = entries_[i];
  out.index = e.id;
  out.camera = e.camera;
  e.rgb.convertTo(out.rgb, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(out.rgb, out.gray, cv::COLOR_RGB2GRAY);
  e.depth.convertTo(out.depth_m, CV_32FC1, 1.0 / 1000.0);
  e.mask.convertTo(out.weight, CV_32FC1);
  if (T_w_c != nullptr) *T_w_c = e.T_w_c;
}

void KeyframeHistory::sample(int k, std::vector<size_t>& out) {
  out.resize(entries_.size());
  std::iota(out.begin(), out.end(), size_t{0});
  const size_t n = std::min(out.size(), static_cast<size_t>(std::max(k, 0)));
  for (size_t j = 0; j < n; ++j) {  // partial Fisher-Yates
    std::uniform_int_distribution<size_t> pick(j, out.size() - 1);
    std::swap(out[j], out[pick(rng_)]);
  }
  out.resize(n);
}

}  // namespace splatmap
