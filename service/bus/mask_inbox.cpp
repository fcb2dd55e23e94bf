#include "service/bus/mask_inbox.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace splatmap::bus {
namespace {

/// A segmenter counts as publishing while its last mask is at most this old.
constexpr auto kAlive = std::chrono::seconds(1);

}  // namespace

MaskInbox::MaskInbox(int capacity) : slots_(static_cast<size_t>(std::max(capacity, 1))) {}

void MaskInbox::put(double t_s, int width, int height, int step, const uint8_t* data) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    Slot& slot = slots_[next_];
    next_ = (next_ + 1) % slots_.size();
    used_ = std::min(used_ + 1, slots_.size());
    slot.t_s = t_s;
    // Copied row by row into the slot's own buffer (reused when the size repeats).
    const cv::Mat in(height, width, CV_8UC1, const_cast<uint8_t*>(data), static_cast<size_t>(step));
    in.copyTo(slot.mask);
    newest_t_s_ = std::max(newest_t_s_, t_s);
    last_put_ = Clock::now();
    ++received_;
  }
  arrived_.notify_all();
}

void MaskInbox::reject(const std::string& why) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (rejected_++ == 0) first_rejection_ = why;
}

void MaskInbox::set_publishers(int count) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    publishers_ = count;
  }
  arrived_.notify_all();
}

int MaskInbox::find(double t_s, double max_dt_s) const {
  int best = -1;
  double best_dt = max_dt_s;
  for (size_t i = 0; i < used_; ++i) {
    const double dt = std::abs(slots_[i].t_s - t_s);
    if (dt <= best_dt) {
      best_dt = dt;
      best = static_cast<int>(i);
    }
  }
  return best;
}

bool MaskInbox::take(double t_s, double max_dt_s, double wait_s, cv::Mat& static_mask) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(wait_s));
  int i = find(t_s, max_dt_s);
  // Wait while a segmenter is there and has not gone past this frame.
  auto present = [&] {
    return (publishers_ > 0 && received_ == 0) || Clock::now() - last_put_ <= kAlive;
  };
  while (i < 0 && newest_t_s_ <= t_s + max_dt_s && present()) {
    if (arrived_.wait_until(lock, deadline) == std::cv_status::timeout) {
      i = find(t_s, max_dt_s);
      break;
    }
    i = find(t_s, max_dt_s);
  }
  if (i < 0) return false;
  const cv::Mat& mask = slots_[static_cast<size_t>(i)].mask;
  cv::resize(mask, resized_, static_mask.size(), 0.0, 0.0, cv::INTER_NEAREST);
  for (int y = 0; y < resized_.rows; ++y) {
    const uint8_t* in = resized_.ptr<uint8_t>(y);
    float* out = static_mask.ptr<float>(y);
    for (int x = 0; x < resized_.cols; ++x) out[x] = in[x] != 0 ? 0.0f : 1.0f;
  }
  return true;
}

int64_t MaskInbox::received() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return received_;
}

int64_t MaskInbox::rejected() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

std::string MaskInbox::first_rejection() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return first_rejection_;
}

Status BusMaskPrior::compute(const ProcessedFrame& frame, cv::Mat& static_mask) {
  if (static_mask.size() != frame.rgb.size() || static_mask.type() != CV_32FC1) {
    static_mask.create(frame.rgb.size(), CV_32FC1);
  }
  if (inbox_.take(frame.t_s, max_dt_s_, wait_s_, static_mask)) return std::nullopt;
  static_mask.setTo(1.0f);
  return Error{ErrorCode::kIoError,
               "no mask on the bus for the frame at t " + std::to_string(frame.t_s) + " s"};
}

}  // namespace splatmap::bus
