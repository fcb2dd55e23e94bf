#pragma once
// Pairs colour and depth images from two unsynchronised streams by nearest timestamp. Each
// stream pushes its images with their capture times; a pair is emitted when a colour image has a
// depth image within `tolerance_s` and no better partner can still arrive (the other stream has
// moved past it). Images that find no partner are dropped and counted.

#include <cstdint>
#include <deque>
#include <opencv2/core.hpp>
#include <optional>

namespace splatmap::camera {

struct StampedImage {
  double t_s = 0.0;  ///< capture time on the pipeline clock, seconds
  cv::Mat image;
};

struct RgbdPair {
  StampedImage color;
  StampedImage depth;
};

struct PairingStats {
  int64_t pairs = 0;
  int64_t color_dropped = 0;  ///< colour images without a depth partner within tolerance
  int64_t depth_dropped = 0;  ///< depth images no colour image used
};

class FramePairer {
 public:
  /// `tolerance_s` > 0: largest |t_color - t_depth| of a pair. `max_queue` >= 1 images kept per
  /// stream while waiting for a partner (older ones are dropped and counted).
  FramePairer(double tolerance_s, int max_queue = 4);

  void push_color(StampedImage image);
  void push_depth(StampedImage image);
  /// The next complete pair, oldest first; nullopt while none is decided yet.
  std::optional<RgbdPair> pop();
  /// Forgets every queued image (after a reconnect: the streams restart).
  void reset();

  const PairingStats& stats() const { return stats_; }

 private:
  double tolerance_s_;
  size_t max_queue_;
  std::deque<StampedImage> color_;
  std::deque<StampedImage> depth_;
  PairingStats stats_;
};

}  // namespace splatmap::camera
