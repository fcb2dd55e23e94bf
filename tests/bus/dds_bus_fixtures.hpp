#pragma once
// Fixtures of the DdsBus tests: a bus configuration isolated from other test processes, random
// Gaussian maps, and an exact comparison of two maps.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "core/map/gaussian_map.hpp"
#include "service/bus/dds_bus.hpp"
#include "tests/bus/dds_test_support.hpp"

namespace splatmap::test {

/// The default bus configuration on `domain_id` with every topic name suffixed by this
/// process's id, so concurrent test processes (other tests, other build trees) never cross.
/// Also points the process at the loopback configuration.
inline bus::DdsConfig isolated_config(uint32_t domain_id) {
  use_loopback_dds();
  bus::DdsConfig config;
  config.domain_id = domain_id;
  const std::string suffix = "_" + std::to_string(getpid());
  for (std::string* topic : {&config.pose_topic, &config.tf_topic, &config.map_points_topic,
                             &config.status_topic, &config.snapshot_topic}) {
    *topic += suffix;
  }
  return config;
}

/// n Gaussians with random (finite, valid) parameters of SH degree `sh_degree`.
inline GaussianMap random_map(size_t n, int sh_degree, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  GaussianMap map(sh_degree);
  map.resize(n);
  for (float& v : map.means()) v = u(rng);
  for (float& v : map.log_scales()) v = u(rng) - 4.0f;
  for (float& v : map.quats()) v = u(rng);
  for (size_t i = 0; i < n; ++i) {  // unit, as in every map (the PLY codec keeps them exactly)
    float* q = &map.quats()[4 * i];
    q[0] = 0.5f + std::abs(u(rng));
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int k = 0; k < 4; ++k) q[k] /= norm;
  }
  for (float& v : map.opacity_logits()) v = u(rng);
  for (float& v : map.sh_dc()) v = u(rng);
  for (float& v : map.sh_rest()) v = u(rng) * 0.1f;
  return map;
}

/// Every parameter array of `got` equals `want` bit for bit (statistics are not compared).
inline void expect_maps_equal(const GaussianMap& got, const GaussianMap& want) {
  ASSERT_EQ(got.size(), want.size());
  ASSERT_EQ(got.sh_degree(), want.sh_degree());
  auto same = [](std::span<const float> a, std::span<const float> b, const char* what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i], b[i]) << what << "[" << i << "]";
    }
  };
  same(got.means(), want.means(), "means");
  same(got.log_scales(), want.log_scales(), "log_scales");
  same(got.quats(), want.quats(), "quats");
  same(got.opacity_logits(), want.opacity_logits(), "opacity_logits");
  same(got.sh_dc(), want.sh_dc(), "sh_dc");
  same(got.sh_rest(), want.sh_rest(), "sh_rest");
}

}  // namespace splatmap::test
