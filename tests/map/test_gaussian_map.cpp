#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/map/gaussian_map.hpp"
#include "map_fixtures.hpp"

namespace splatmap {
namespace {

TEST(GaussianMap, PushBackAndGetRoundTrip) {
  GaussianMap map(2);
  EXPECT_EQ(map.sh_rest_stride(), 24u);
  GaussianParams p;
  p.mean = {1, 2, 3};
  p.log_scale = {-1, -2, -3};
  p.quat = {0.5f, 0.5f, -0.5f, 0.5f};
  p.opacity_logit = 1.5f;
  p.sh_dc = {0.1f, 0.2f, 0.3f};
  p.sh_rest.resize(24);
  for (size_t j = 0; j < 24; ++j) p.sh_rest[j] = static_cast<float>(j);
  map.push_back(GaussianParams{.sh_rest = std::vector<float>(24, 0.0f)});
  map.push_back(p);
  ASSERT_EQ(map.size(), 2u);
  const GaussianParams q = map.get(1);
  EXPECT_EQ(q.mean, p.mean);
  EXPECT_EQ(q.log_scale, p.log_scale);
  EXPECT_EQ(q.quat, p.quat);
  EXPECT_EQ(q.opacity_logit, p.opacity_logit);
  EXPECT_EQ(q.sh_dc, p.sh_dc);
  EXPECT_EQ(q.sh_rest, p.sh_rest);
  EXPECT_EQ(map.quats()[4], 0.5f);  // w first in the flat array
  EXPECT_EQ(map.sh_rest()[24 + 5], 5.0f);
  EXPECT_EQ(map.stats().times_seen[1], 0u);
  EXPECT_EQ(map.stats().created_frame.size(), 2u);
  EXPECT_FALSE(map.validate().has_value());
  map.clear();
  EXPECT_TRUE(map.empty());
  EXPECT_TRUE(map.stats().max_radius_px.empty());
}

TEST(GaussianMap, ResizeFillsNeutralGaussians) {
  GaussianMap map(1);
  map.resize(3);
  EXPECT_EQ(map.get(2).quat, Eigen::Vector4f(1, 0, 0, 0));
  EXPECT_EQ(map.sh_rest().size(), 27u);
  EXPECT_FLOAT_EQ(sigmoid(map.opacity_logits()[1]), 0.5f);
  EXPECT_FALSE(map.validate().has_value());
}

TEST(GaussianMap, PushBackWithWrongShRestSizeAborts) {
  GaussianMap map(1);
  EXPECT_DEATH(map.push_back(GaussianParams{}), "sh_rest");
}

TEST(GaussianMap, ColourAndOpacityHelpers) {
  EXPECT_FLOAT_EQ(kShC0, static_cast<float>(0.5 / std::sqrt(std::numbers::pi)));
  EXPECT_FLOAT_EQ(sh_dc_to_rgb(0.0f), 0.5f);
  EXPECT_FLOAT_EQ(sh_dc_to_rgb(1.0f), 0.5f + 0.28209479177387814f);
  for (float rgb : {0.0f, 0.25f, 0.5f, 1.0f}) {
    EXPECT_NEAR(sh_dc_to_rgb(rgb_to_sh_dc(rgb)), rgb, 1e-6);
  }
  EXPECT_FLOAT_EQ(sigmoid(0.0f), 0.5f);
  for (float x : {-5.0f, -0.5f, 0.0f, 2.0f, 7.0f}) EXPECT_NEAR(logit(sigmoid(x)), x, 1e-3);
  EXPECT_NEAR(logit(0.9f), std::log(9.0f), 1e-5);
  EXPECT_TRUE(std::isfinite(logit(0.0f)));
  EXPECT_TRUE(std::isfinite(logit(1.0f)));
  EXPECT_LT(logit(0.0f), -10.0f);
  EXPECT_GT(logit(1.0f), 10.0f);
}

/// Map where every value of Gaussian i encodes i, so a compaction error shows up as a wrong i.
GaussianMap indexed_map(size_t n) {
  GaussianMap map(1);
  for (size_t i = 0; i < n; ++i) {
    const float f = static_cast<float>(i);
    GaussianParams p;
    p.mean = {f, f + 0.1f, f + 0.2f};
    p.log_scale = {-f, -f, -f};
    p.quat = {1.0f, f, 0.0f, 0.0f};
    p.opacity_logit = f * 10.0f;
    p.sh_dc = {f, 2 * f, 3 * f};
    p.sh_rest.assign(9, f);
    p.sh_rest[8] = f + 0.5f;
    map.push_back(p);
    map.stats().times_seen[i] = static_cast<uint32_t>(i + 1);
    map.stats().optimised_steps[i] = static_cast<uint32_t>(10 * i + 3);
    map.stats().contribution_sum[i] = f + 0.25f;
    map.stats().max_radius_px[i] = 2 * f;
    map.stats().created_frame[i] = 100 + static_cast<int64_t>(i);
  }
  return map;
}

TEST(GaussianMap, CompactRemapsEveryArrayAndStats) {
  GaussianMap map = indexed_map(6);
  std::vector<float> adam_m(6 * 3);  // an optimiser's per-Gaussian state, [N, 3]
  for (size_t k = 0; k < adam_m.size(); ++k) adam_m[k] = static_cast<float>(k);
  const std::vector<int32_t> remap = map.compact({0, 1, 1, 0, 0, 1});
  EXPECT_EQ(remap, (std::vector<int32_t>{-1, 0, 1, -1, -1, 2}));
  ASSERT_EQ(map.size(), 3u);
  EXPECT_FALSE(map.validate().has_value());
  const size_t old_index[] = {1, 2, 5};
  for (size_t i = 0; i < 3; ++i) {
    const float f = static_cast<float>(old_index[i]);
    const GaussianParams p = map.get(i);
    EXPECT_EQ(p.mean, Eigen::Vector3f(f, f + 0.1f, f + 0.2f));
    EXPECT_EQ(p.log_scale, Eigen::Vector3f::Constant(-f));
    EXPECT_EQ(p.quat, Eigen::Vector4f(1.0f, f, 0.0f, 0.0f));
    EXPECT_EQ(p.opacity_logit, f * 10.0f);
    EXPECT_EQ(p.sh_dc, Eigen::Vector3f(f, 2 * f, 3 * f));
    EXPECT_EQ(p.sh_rest[0], f);
    EXPECT_EQ(p.sh_rest[8], f + 0.5f);
    EXPECT_EQ(map.stats().times_seen[i], old_index[i] + 1);
    EXPECT_EQ(map.stats().optimised_steps[i], 10 * old_index[i] + 3);
    EXPECT_EQ(map.stats().contribution_sum[i], f + 0.25f);
    EXPECT_EQ(map.stats().max_radius_px[i], 2 * f);
    EXPECT_EQ(map.stats().created_frame[i], 100 + static_cast<int64_t>(old_index[i]));
  }
  apply_remap(remap, 3, adam_m);
  EXPECT_EQ(adam_m, (std::vector<float>{3, 4, 5, 6, 7, 8, 15, 16, 17}));
}

TEST(GaussianMap, CompactKeepAllAndNone) {
  GaussianMap map = indexed_map(4);
  EXPECT_EQ(map.compact({1, 1, 1, 1}), (std::vector<int32_t>{0, 1, 2, 3}));
  EXPECT_EQ(map.get(3).opacity_logit, 30.0f);
  EXPECT_EQ(map.compact({0, 0, 0, 0}), (std::vector<int32_t>(4, -1)));
  EXPECT_TRUE(map.empty());
  EXPECT_TRUE(map.stats().times_seen.empty());
  EXPECT_TRUE(map.sh_rest().empty());
  EXPECT_FALSE(map.validate().has_value());
}

TEST(GaussianMap, ValidateNamesTheProblem) {
  GaussianMap map = indexed_map(4);
  map.means()[3 * 2 + 1] = std::numeric_limits<float>::quiet_NaN();
  auto err = map.validate();
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("gaussian 2"), std::string::npos) << err->detail;
  EXPECT_NE(err->detail.find("mean"), std::string::npos) << err->detail;

  map = indexed_map(4);
  map.sh_rest()[9 * 3] = std::numeric_limits<float>::infinity();
  err = map.validate();
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("gaussian 3: sh_rest"), std::string::npos) << err->detail;

  map = indexed_map(4);
  std::fill_n(map.quats().begin() + 4, 4, 0.0f);
  err = map.validate();
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("gaussian 1: quaternion is zero"), std::string::npos);

  map = indexed_map(4);
  map.stats().max_radius_px.push_back(1.0f);
  err = map.validate();
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("size"), std::string::npos);
}

}  // namespace
}  // namespace splatmap
