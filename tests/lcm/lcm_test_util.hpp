#pragma once
// Shared helpers of the LCM tests: temp paths, byte-exact image comparison, small test data.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>

#include "core/frame/rgbd_frame.hpp"
#include "core/map/gaussian_map.hpp"
#include "drivers/synthetic/synthetic_config.hpp"

namespace splatmap::test {

/// A fresh (removed) path in the temp folder, unique per test process.
inline std::filesystem::path temp_path(const std::string& name) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                  ("splatmap_test_lcm_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  return p;
}

/// Same type, size and bytes (NaN payloads included).
inline ::testing::AssertionResult same_bytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size()) {
    return ::testing::AssertionFailure() << "type or size differs";
  }
  const size_t row_bytes = a.cols * a.elemSize();
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), row_bytes) != 0) {
      return ::testing::AssertionFailure() << "row " << y << " differs";
    }
  }
  return ::testing::AssertionSuccess();
}

/// Every field of two frames, bit for bit.
inline void expect_same_frame(const RgbdFrame& a, const RgbdFrame& b) {
  EXPECT_EQ(a.index, b.index);
  EXPECT_EQ(a.t_s, b.t_s);
  EXPECT_TRUE(same_bytes(a.rgb, b.rgb)) << "rgb, frame " << a.index;
  EXPECT_TRUE(same_bytes(a.depth_m, b.depth_m)) << "depth, frame " << a.index;
  EXPECT_EQ(a.mask.empty(), b.mask.empty());
  if (!a.mask.empty()) {
    EXPECT_TRUE(same_bytes(a.mask, b.mask)) << "mask, frame " << a.index;
  }
  EXPECT_EQ(a.no_data.empty(), b.no_data.empty());
  if (!a.no_data.empty()) {
    EXPECT_TRUE(same_bytes(a.no_data, b.no_data)) << "no_data, frame " << a.index;
  }
  EXPECT_EQ(a.camera.fx, b.camera.fx);
  EXPECT_EQ(a.camera.fy, b.camera.fy);
  EXPECT_EQ(a.camera.cx, b.camera.cx);
  EXPECT_EQ(a.camera.cy, b.camera.cy);
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_EQ(a.camera.height, b.camera.height);
  EXPECT_EQ(a.camera.distortion, b.camera.distortion);
  ASSERT_EQ(a.T_w_c_gt.has_value(), b.T_w_c_gt.has_value());
  if (a.T_w_c_gt) {
    EXPECT_EQ(a.T_w_c_gt->rotation().coeffs(), b.T_w_c_gt->rotation().coeffs());
    EXPECT_EQ(a.T_w_c_gt->translation(), b.T_w_c_gt->translation());
  }
}

/// A 160x120 synthetic scene with the walking person (masks) and sensor noise (depth holes).
inline SyntheticConfig small_synthetic(int frames) {
  SyntheticConfig c;
  c.camera = PinholeCamera{}.scaled(2);
  c.num_frames = frames;
  c.moving_object = true;
  c.depth_noise = true;
  return c;
}

/// A map of n Gaussians with distinct values in every array.
inline GaussianMap test_map(size_t n, int sh_degree) {
  GaussianMap map(sh_degree);
  map.resize(n);
  auto fill = [](std::span<float> values, float offset) {
    for (size_t i = 0; i < values.size(); ++i) values[i] = offset + 0.001f * i;
  };
  fill(map.means(), 1.0f);
  fill(map.log_scales(), -3.0f);
  fill(map.quats(), 0.5f);
  fill(map.opacity_logits(), 0.25f);
  fill(map.sh_dc(), -0.75f);
  fill(map.sh_rest(), 0.125f);
  return map;
}

/// The parameter arrays of two maps are equal, value for value.
inline void expect_same_map(const GaussianMap& a, const GaussianMap& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.sh_degree(), b.sh_degree());
  auto same = [](std::span<const float> x, std::span<const float> y) {
    return x.size() == y.size() &&
           (x.empty() || std::memcmp(x.data(), y.data(), x.size_bytes()) == 0);
  };
  EXPECT_TRUE(same(a.means(), b.means()));
  EXPECT_TRUE(same(a.log_scales(), b.log_scales()));
  EXPECT_TRUE(same(a.quats(), b.quats()));
  EXPECT_TRUE(same(a.opacity_logits(), b.opacity_logits()));
  EXPECT_TRUE(same(a.sh_dc(), b.sh_dc()));
  EXPECT_TRUE(same(a.sh_rest(), b.sh_rest()));
}

}  // namespace splatmap::test
