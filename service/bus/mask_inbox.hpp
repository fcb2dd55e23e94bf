#pragma once
// Dynamic-object masks from an external segmenter on the bus (pipeline.masking.semantic: bus).
// DdsBus's reader on bus.dds.mask_topic (sensor_msgs/Image mono8, idl/dds/ros_image.idl) puts
// each mask into a MaskInbox; BusMaskPrior, the pipeline's semantic prior, takes the one whose
// stamp matches the frame's capture time.
//
// Matching: the mask nearest the frame's t_s within bus.dds.mask_max_dt_ms. A segmenter runs
// beside tracking, so a frame's mask may arrive after the frame: tracking waits up to
// bus.dds.mask_wait_ms for it, but only while a segmenter is there (its writer is matched and it
// has not yet sent a mask, or a mask arrived within the last second) and has not already sent a
// newer one (then this frame's never comes).
// A frame without a mask is used unmasked and counted as a prior failure.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/masking/semantic_prior.hpp"

namespace splatmap::bus {

class MaskInbox {
 public:
  /// Keeps the latest `capacity` masks (>= 1); the oldest goes first.
  explicit MaskInbox(int capacity);

  /// Stores a mono8 mask (rows of `step` bytes, non-zero = dynamic) taken at t_s.
  void put(double t_s, int width, int height, int step, const uint8_t* data);
  /// Counts a message that is not a usable mask; the first reason is kept.
  void reject(const std::string& why);
  /// The number of segmenters (matched writers) now on the topic.
  void set_publishers(int count);

  /// Writes the mask of the frame taken at t_s to static_mask (its size and type, [H, W]
  /// CV_32FC1, stay: 1 static, 0 dynamic; nearest-neighbour resize), waiting as the header
  /// says. False when there is none (static_mask untouched).
  bool take(double t_s, double max_dt_s, double wait_s, cv::Mat& static_mask);

  int64_t received() const;
  int64_t rejected() const;
  std::string first_rejection() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Slot {
    double t_s = 0.0;
    cv::Mat mask;  // CV_8UC1, non-zero = dynamic
  };
  /// Index of the slot nearest t_s within max_dt_s, or -1 (mutex_ held).
  int find(double t_s, double max_dt_s) const;

  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<Slot> slots_;  // ring, filled up to `used_`
  size_t next_ = 0;
  size_t used_ = 0;
  double newest_t_s_ = -1e300;
  Clock::time_point last_put_{};
  int publishers_ = 0;
  int64_t received_ = 0;
  int64_t rejected_ = 0;
  std::string first_rejection_;
  cv::Mat resized_;  // take()'s scratch, reused
};

/// The semantic prior of masking.semantic bus: M_sem from the inbox, matched by capture time.
class BusMaskPrior final : public SemanticPrior {
 public:
  /// `inbox` must outlive the prior.
  BusMaskPrior(MaskInbox& inbox, double max_dt_s, double wait_s)
      : inbox_(inbox), max_dt_s_(max_dt_s), wait_s_(wait_s) {}
  Status compute(const ProcessedFrame& frame, cv::Mat& static_mask) override;
  const char* name() const override { return "bus"; }

 private:
  MaskInbox& inbox_;
  double max_dt_s_;
  double wait_s_;
};

}  // namespace splatmap::bus
