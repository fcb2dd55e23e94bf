#include "drivers/synthetic/sensor_noise.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/check.hpp"
#include "drivers/synthetic/parallel_for.hpp"
#include "drivers/synthetic/random.hpp"

namespace splatmap::synthetic {
namespace {

// sigma_z(z) = kSigmaBase + kSigmaQuad * (z - kSigmaZ0)^2, metres (Nguyen et al. 2012, Eq. 6).
constexpr double kSigmaBase = 0.0012;
constexpr double kSigmaQuad = 0.0019;
constexpr double kSigmaZ0 = 0.4;
constexpr uint64_t kBlobStream = 0xB10B;  // key of the dropout-blob generator
constexpr uint64_t kStreamsPerPixel = 2;  // random draws per pixel: depth, colour
constexpr int kRoundShift = 256;          // truncating x + 256.5 rounds x for x > -256
constexpr float kRoundOffset = kRoundShift + 0.5f;

// The sensor model's parameters, in float for the per-pixel loop.
struct NoiseParams {
  uint64_t key;  // hash of (seed, frame index)
  float max_range_m;
  float edge_jump_rel;
  float grazing_cos_min;
  float color_sigma;
  bool quantize;
  float disparity_depth;  // fx * baseline: disparity (px) times depth (m)
  float disparity_step_px;
};

// Rows v - 1, v and v + 1 of the clean depth (the edge row repeats at the border).
struct Rows {
  const float* up;
  const float* mid;
  const float* down;
  int width;
};

bool is_hole(const NoiseParams& p, const Rows& rows, float cos_incidence, int u) {
  const float z = rows.mid[u];
  const float jump = p.edge_jump_rel * z;
  const float left = rows.mid[u > 0 ? u - 1 : u];
  const float right = rows.mid[u + 1 < rows.width ? u + 1 : u];
  return (z > p.max_range_m) | (cos_incidence < p.grazing_cos_min) | (std::abs(left - z) > jump) |
         (std::abs(right - z) > jump) | (std::abs(rows.up[u] - z) > jump) |
         (std::abs(rows.down[u] - z) > jump);
}

float noisy_depth(const NoiseParams& p, float z, uint64_t pixel) {
  const auto sigma = static_cast<float>(kinect_axial_sigma_m(z));
  const float zn = z + sigma * normal_from_bits(stream_bits(p.key, pixel * kStreamsPerPixel));
  if (!p.quantize) return zn;
  const float step = p.disparity_step_px;
  const float disparity = std::max(step, std::round(p.disparity_depth / zn / step) * step);
  return p.disparity_depth / disparity;
}

void add_colour_noise(const NoiseParams& p, uint64_t pixel, uint8_t* rgb) {  // rgb: [3]
  const uint64_t bits = stream_bits(p.key, pixel * kStreamsPerPixel + 1);
  for (int c = 0; c < 3; ++c) {
    const float e = p.color_sigma * triangular_from_bits(bits, c);
    const int value = static_cast<int>(rgb[c] + e + kRoundOffset) - kRoundShift;
    rgb[c] = static_cast<uint8_t>(std::clamp(value, 0, 255));
  }
}

void noise_rows(const NoiseParams& p, const cv::Mat& clean, const cv::Mat& cos_incidence,
                int v_begin, int v_end, cv::Mat& depth_m, cv::Mat& rgb) {
  for (int v = v_begin; v < v_end; ++v) {
    const Rows rows{clean.ptr<float>(std::max(v - 1, 0)), clean.ptr<float>(v),
                    clean.ptr<float>(std::min(v + 1, clean.rows - 1)), clean.cols};
    const float* cos_row = cos_incidence.ptr<float>(v);
    auto* out = depth_m.ptr<float>(v);
    auto* px = rgb.ptr<uint8_t>(v);
    const uint64_t row_start = static_cast<uint64_t>(v) * static_cast<uint64_t>(clean.cols);
    for (int u = 0; u < clean.cols; ++u) {
      const uint64_t pixel = row_start + static_cast<uint64_t>(u);
      out[u] = is_hole(p, rows, cos_row[u], u) ? 0.0f : noisy_depth(p, rows.mid[u], pixel);
      if (p.color_sigma > 0.0f) add_colour_noise(p, pixel, px + 3 * u);
    }
  }
}

void add_dropout_blobs(const SyntheticConfig& config, uint64_t key, cv::Mat& depth_m) {
  Rng rng(hash64(key, kBlobStream));
  for (int i = 0; i < config.dropout_blobs; ++i) {
    const double bu = rng.uniform(0.0, depth_m.cols), bv = rng.uniform(0.0, depth_m.rows);
    const double r = rng.uniform(1.0, config.dropout_radius_px);
    const int v0 = std::max(0, static_cast<int>(bv - r));
    const int v1 = std::min(depth_m.rows - 1, static_cast<int>(bv + r));
    const int u0 = std::max(0, static_cast<int>(bu - r));
    const int u1 = std::min(depth_m.cols - 1, static_cast<int>(bu + r));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        if ((u - bu) * (u - bu) + (v - bv) * (v - bv) <= r * r) depth_m.at<float>(v, u) = 0.0f;
      }
    }
  }
}

}  // namespace

double kinect_axial_sigma_m(double z_m) {
  return kSigmaBase + kSigmaQuad * (z_m - kSigmaZ0) * (z_m - kSigmaZ0);
}

void apply_sensor_noise(const SyntheticConfig& config, int64_t frame_index,
                        const cv::Mat& clean_depth_m, const cv::Mat& cos_incidence,
                        cv::Mat& depth_m, cv::Mat& rgb) {
  SPLATMAP_CHECK(clean_depth_m.data != depth_m.data, "noisy depth must not alias the clean one");
  const uint64_t key = hash64(config.seed, static_cast<uint64_t>(frame_index));
  depth_m.create(clean_depth_m.size(), CV_32FC1);
  const NoiseParams p{key,
                      static_cast<float>(config.max_range_m),
                      static_cast<float>(config.edge_jump_rel),
                      static_cast<float>(config.grazing_cos_min),
                      static_cast<float>(config.color_noise_sigma),
                      config.quantize_disparity,
                      static_cast<float>(config.camera.fx * config.disparity_baseline_m),
                      static_cast<float>(config.disparity_step_px)};
  parallel_for_chunks(depth_m.rows, config.num_threads, [&](int64_t begin, int64_t end, int) {
    noise_rows(p, clean_depth_m, cos_incidence, static_cast<int>(begin), static_cast<int>(end),
               depth_m, rgb);
  });
  add_dropout_blobs(config, key, depth_m);
}

}  // namespace splatmap::synthetic
