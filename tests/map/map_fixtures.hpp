#pragma once
// Gaussian maps with known contents for the map tests, and little-endian byte helpers for
// writing PLY files by hand.

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>

#include "core/map/gaussian_map.hpp"

namespace splatmap::test {

/// Exactly representable unit quaternions (w, x, y, z) used by formula_map().
inline constexpr std::array<std::array<float, 4>, 6> kFormulaQuats = {{{1, 0, 0, 0},
                                                                       {0, 1, 0, 0},
                                                                       {0, 0, 1, 0},
                                                                       {0, 0, 0, 1},
                                                                       {0.5f, 0.5f, 0.5f, 0.5f},
                                                                       {0.5f, -0.5f, 0.5f, -0.5f}}};

/// Map whose values follow a formula of exact binary fractions; check_ply_plyfile.py computes
/// the same formula, so both sides compare with ==.
inline GaussianMap formula_map(int sh_degree, size_t n) {
  GaussianMap map(sh_degree);
  for (size_t i = 0; i < n; ++i) {
    GaussianParams p;
    for (int c = 0; c < 3; ++c) {
      p.mean[c] = static_cast<float>((3 * i + c) % 11) * 0.5f - 2.5f;
      p.log_scale[c] = -static_cast<float>((i + c) % 5) * 0.25f - 1.0f;
      p.sh_dc[c] = static_cast<float>((i + 2 * c) % 7) * 0.125f - 0.375f;
    }
    const auto& q = kFormulaQuats[i % kFormulaQuats.size()];
    p.quat = Eigen::Vector4f(q[0], q[1], q[2], q[3]);
    p.opacity_logit = static_cast<float>(i % 9) * 0.5f - 2.0f;
    p.sh_rest.resize(map.sh_rest_stride());
    for (size_t j = 0; j < p.sh_rest.size(); ++j) {
      p.sh_rest[j] = static_cast<float>((5 * i + j) % 13) * 0.0625f - 0.375f;
    }
    map.push_back(p);
  }
  return map;
}

/// Map of random values (unit quaternions normalised in float), with a -0.0 and a subnormal
/// so that bit-exact comparisons mean something.
inline GaussianMap random_map(int sh_degree, size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  GaussianMap map(sh_degree);
  for (size_t i = 0; i < n; ++i) {
    GaussianParams p;
    p.mean = Eigen::Vector3f(u(rng), u(rng), u(rng)) * 3.0f;
    p.log_scale = Eigen::Vector3f(u(rng), u(rng), u(rng)) - Eigen::Vector3f::Constant(3.0f);
    p.quat = Eigen::Vector4f(g(rng), g(rng), g(rng), g(rng)).normalized();
    p.opacity_logit = u(rng) * 2.0f;
    p.sh_dc = Eigen::Vector3f(u(rng), u(rng), u(rng));
    p.sh_rest.resize(map.sh_rest_stride());
    for (float& v : p.sh_rest) v = u(rng) * 0.2f;
    map.push_back(p);
  }
  if (n > 0) {
    map.means()[0] = -0.0f;
    map.sh_dc()[0] = 1e-40f;  // subnormal
  }
  return map;
}

/// Every parameter array equal bit for bit (statistics are not compared).
inline ::testing::AssertionResult maps_bit_equal(const GaussianMap& a, const GaussianMap& b) {
  if (a.sh_degree() != b.sh_degree() || a.size() != b.size()) {
    return ::testing::AssertionFailure() << "degree/size " << a.sh_degree() << "/" << a.size()
                                         << " vs " << b.sh_degree() << "/" << b.size();
  }
  const std::pair<const char*, std::pair<std::span<const float>, std::span<const float>>> arrays[] =
      {{"means", {a.means(), b.means()}},
       {"log_scales", {a.log_scales(), b.log_scales()}},
       {"quats", {a.quats(), b.quats()}},
       {"opacity_logits", {a.opacity_logits(), b.opacity_logits()}},
       {"sh_dc", {a.sh_dc(), b.sh_dc()}},
       {"sh_rest", {a.sh_rest(), b.sh_rest()}}};
  for (const auto& [name, pair] : arrays) {
    for (size_t k = 0; k < pair.first.size(); ++k) {
      if (std::bit_cast<uint32_t>(pair.first[k]) != std::bit_cast<uint32_t>(pair.second[k])) {
        return ::testing::AssertionFailure()
               << name << "[" << k << "]: " << pair.first[k] << " vs " << pair.second[k];
      }
    }
  }
  return ::testing::AssertionSuccess();
}

inline void append_u32_le(std::string& out, uint32_t u) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((u >> (8 * b)) & 0xffu));
}
inline void append_f32_le(std::string& out, float v) {
  append_u32_le(out, std::bit_cast<uint32_t>(v));
}
inline void append_f64_le(std::string& out, double v) {
  const auto u = std::bit_cast<uint64_t>(v);
  append_u32_le(out, static_cast<uint32_t>(u & 0xffffffffu));
  append_u32_le(out, static_cast<uint32_t>(u >> 32));
}

/// Bytes from the start of an encoded PLY to just after "end_header\n".
inline size_t header_size(const std::string& ply) {
  const std::string end = "end_header\n";
  const size_t at = ply.find(end);
  return at == std::string::npos ? 0 : at + end.size();
}

}  // namespace splatmap::test
