#pragma once
// The keyframe history of stochastic backtracking (DynaLite-GS Sec. III-C, Eqs. 13-15): keyframes
// that left the mapping window, kept small (processing resolution, 8-bit colour, 16-bit
// millimetre depth, 8-bit M_back: 6 bytes a pixel) as a uniform random sample of every keyframe
// offered (reservoir sampling, capacity history_size), so old places stay represented on long
// runs. Not downscaled: a map fitted at a coarser resolution than it was seeded at shrinks its
// Gaussians to the coarse footprint (measured: -5 dB on the synthetic scene at half size).

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "core/frame/processed_frame.hpp"
#include "core/geometry/se3.hpp"

namespace splatmap {

class KeyframeHistory {
 public:
  KeyframeHistory(int capacity, uint32_t seed);

  /// Offers a keyframe leaving the window (frame, pose, its M_back [H, W] CV_32FC1).
  void offer(int64_t id, const ProcessedFrame& frame, const SE3& T_w_c, const cv::Mat& back_mask);
  size_t size() const { return entries_.size(); }
  void clear();
  /// Bytes of the stored images.
  int64_t bytes() const;
  /// Entry i as a frame for the mapping loss (weight = M_back), reusing out's buffers; *T_w_c
  /// gets its pose.
  void load(size_t i, ProcessedFrame& out, SE3* T_w_c) const;
  /// Draws min(k, size()) distinct entries into `out`.
  void sample(int k, std::vector<size_t>& out);

 private:
  struct Entry {
    int64_t id = 0;
    SE3 T_w_c;
    PinholeCamera camera;
    cv::Mat rgb;    // CV_8UC3
    cv::Mat depth;  // CV_16UC1, millimetres, 0 = invalid
    cv::Mat mask;   // CV_8UC1, 1 = use
  };
  void store(Entry& e, int64_t id, const ProcessedFrame& frame, const SE3& T_w_c,
             const cv::Mat& back_mask) const;

  int capacity_;
  int64_t offered_ = 0;
  std::vector<Entry> entries_;
  std::mt19937 rng_;
};

}  // namespace splatmap
