#include "core/frame/processed_frame.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/common/check.hpp"

namespace splatmap {

Status ProcessingConfig::validate() const {
  auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, m}; };
  if (width < 0) return bad("processing.width must be >= 0, got " + std::to_string(width));
  if (!(min_depth_m >= 0.0)) return bad("processing.min_depth_m must be >= 0");
  if (!(max_depth_m > min_depth_m)) return bad("processing.max_depth_m must be > min_depth_m");
  return std::nullopt;
}

ProcessedFrame ProcessedFrame::clone() const {
  ProcessedFrame out = *this;
  out.rgb = rgb.clone();
  out.gray = gray.clone();
  out.depth_m = depth_m.clone();
  out.weight = weight.clone();
  out.reference_mask = reference_mask.clone();
  out.no_data = no_data.clone();
  return out;
}

namespace {

/// Camera for an output of width w (pixel centres kept consistent as in PinholeCamera::scaled).
PinholeCamera resized_camera(const PinholeCamera& in, int w, int h) {
  PinholeCamera out = in;
  const double sx = static_cast<double>(w) / in.width;
  const double sy = static_cast<double>(h) / in.height;
  out.fx = in.fx * sx;
  out.fy = in.fy * sy;
  out.cx = (in.cx + 0.5) * sx - 0.5;
  out.cy = (in.cy + 0.5) * sy - 0.5;
  out.width = w;
  out.height = h;
  out.distortion = {};
  return out;
}

/// Valid depths of a block that agree within this fraction of the nearest are averaged.
constexpr float kBlockAgreeRel = 0.02f;

struct BlockDepth {
  float depth_m = 0.0f;  // 0 = invalid
  bool masked = false;
};

/// Depth of the source block [x0, x1) x [y0, y1): the mean of its valid samples when they agree
/// (one surface), else the nearest sample (never a blend across a depth edge); masked if any
/// sample is masked.
BlockDepth block_depth(const RgbdFrame& frame, const ProcessingConfig& config, int x0, int x1,
                       int y0, int y1) {
  BlockDepth out;
  float sum = 0.0f, lo = 0.0f, hi = 0.0f;
  int n = 0;
  for (int y = y0; y < y1; ++y) {
    const float* src = frame.depth_m.ptr<float>(y);
    const uint8_t* msk = frame.mask.empty() ? nullptr : frame.mask.ptr<uint8_t>(y);
    for (int x = x0; x < x1; ++x) {
      out.masked = out.masked || (msk != nullptr && msk[x] != 0);
      const float d = src[x];
      if (!(std::isfinite(d) && d >= config.min_depth_m && d <= config.max_depth_m)) continue;
      lo = n == 0 ? d : std::min(lo, d);
      hi = n == 0 ? d : std::max(hi, d);
      sum += d;
      ++n;
    }
  }
  if (n > 0) out.depth_m = (hi - lo <= kBlockAgreeRel * lo) ? sum / static_cast<float>(n) : lo;
  return out;
}

/// Mean colour of the source block [x0, x1) x [y0, y1), in [0, 1] (for an integer scale, the
/// area average cv::INTER_AREA computes, without its 8-bit rounding).
cv::Vec3f block_colour(const RgbdFrame& frame, int x0, int x1, int y0, int y1) {
  int sum[3] = {0, 0, 0};
  for (int y = y0; y < y1; ++y) {
    const uint8_t* src = frame.rgb.ptr<uint8_t>(y) + 3 * x0;
    for (int x = x0; x < x1; ++x, src += 3) {
      sum[0] += src[0];
      sum[1] += src[1];
      sum[2] += src[2];
    }
  }
  const float scale = 1.0f / (255.0f * static_cast<float>((x1 - x0) * (y1 - y0)));
  return {sum[0] * scale, sum[1] * scale, sum[2] * scale};
}

}  // namespace

void prepare_frame(const RgbdFrame& frame, const ProcessingConfig& config, ProcessedFrame& out) {
  SPLATMAP_CHECK(!validate_frame(frame), "prepare_frame: invalid frame");
  const int w = config.width > 0 ? config.width : frame.width();
  const int h =
      config.width > 0
          ? static_cast<int>(std::lround(static_cast<double>(frame.height()) * w / frame.width()))
          : frame.height();
  out.index = frame.index;
  out.t_s = frame.t_s;
  out.T_w_c_gt = frame.T_w_c_gt;
  out.camera = resized_camera(frame.camera, w, h);

  const bool same_size = w == frame.width() && h == frame.height();
  if (same_size) {
    frame.rgb.convertTo(out.rgb, CV_32FC3, 1.0 / 255.0);
  } else {
    out.rgb.create(h, w, CV_32FC3);  // filled per block below (cv::resize allocates per call)
  }

  out.depth_m.create(h, w, CV_32FC1);
  out.weight.create(h, w, CV_32FC1);
  if (frame.no_data.empty()) {
    out.no_data.release();
  } else if (same_size) {
    frame.no_data.copyTo(out.no_data);
  } else {
    out.no_data.create(h, w, CV_8UC1);  // filled per block below
  }
  for (int y = 0; y < h; ++y) {
    const int y0 = y * frame.height() / h;
    const int y1 = std::max(y0 + 1, (y + 1) * frame.height() / h);
    for (int x = 0; x < w; ++x) {
      const int x0 = x * frame.width() / w;
      const int x1 = std::max(x0 + 1, (x + 1) * frame.width() / w);
      if (!same_size) {
        out.rgb.at<cv::Vec3f>(y, x) = block_colour(frame, x0, x1, y0, y1);
      }
      const BlockDepth b = block_depth(frame, config, x0, x1, y0, y1);
      out.depth_m.at<float>(y, x) = b.depth_m;
      out.weight.at<float>(y, x) = b.masked ? 0.0f : 1.0f;
      if (!frame.no_data.empty() && !same_size) {  // any no-data sample marks the block
        uint8_t any = 0;
        for (int yy = y0; yy < y1; ++yy) {
          for (int xx = x0; xx < x1; ++xx) any |= frame.no_data.at<uint8_t>(yy, xx);
        }
        out.no_data.at<uint8_t>(y, x) = any != 0 ? 255 : 0;
      }
    }
  }
  cv::cvtColor(out.rgb, out.gray, cv::COLOR_RGB2GRAY);
}

RgbdFrame to_rgbd_frame(const ProcessedFrame& frame) {
  RgbdFrame out;
  out.index = frame.index;
  out.t_s = frame.t_s;
  out.camera = frame.camera;
  out.T_w_c_gt = frame.T_w_c_gt;
  frame.rgb.convertTo(out.rgb, CV_8UC3, 255.0);
  out.depth_m = frame.depth_m.clone();
  cv::compare(frame.weight, 0.5, out.mask, cv::CMP_LT);
  return out;
}

}  // namespace splatmap
