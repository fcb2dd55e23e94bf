#include "drivers/dataset/paced_source.hpp"

#include <cmath>
#include <string>

namespace splatmap {

Status PacingConfig::validate() const {
  if (!(speed > 0.0) || !std::isfinite(speed)) {
    return Error{ErrorCode::kInvalidArgument,
                 "pacing.speed must be > 0, got " + std::to_string(speed)};
  }
  return std::nullopt;
}

PacedSource::PacedSource(std::unique_ptr<FrameSource> inner, const PacingConfig& config)
    : inner_(std::move(inner)), config_(config) {
  SPLATMAP_CHECK(inner_ != nullptr, "PacedSource needs an inner source");
  SPLATMAP_CHECK(!config_.validate().has_value(), "PacingConfig does not validate");
}

void PacedSource::interrupt() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  wake_.notify_all();
  inner_->interrupt();
}

ReadResult PacedSource::next(RgbdFrame& frame) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (interrupted_) return counted(ReadResult::end());
  }
  ReadResult r = inner_->next(frame);
  if (r.status != ReadStatus::kFrame || !config_.real_time) return counted(std::move(r));
  if (!first_wall_) {
    first_wall_ = Clock::now();
    first_t_s_ = frame.t_s;
    return counted(std::move(r));
  }
  const std::chrono::duration<double> offset((frame.t_s - first_t_s_) / config_.speed);
  const Clock::time_point due = *first_wall_ + std::chrono::duration_cast<Clock::duration>(offset);
  std::unique_lock<std::mutex> lock(mutex_);
  if (wake_.wait_until(lock, due, [&] { return interrupted_; })) return counted(ReadResult::end());
  return counted(std::move(r));
}

}  // namespace splatmap
