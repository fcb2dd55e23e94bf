#pragma once
// Deterministic random numbers for the synthetic scene. SplitMix64 (Steele, Lea, Flood 2014) gives
// the same bits on every platform, unlike the std:: distributions, so frames are reproducible.

#include <cstdint>

namespace splatmap::synthetic {

/// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
inline uint64_t mix64(uint64_t x) {
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ull;  // 2^64 / golden ratio, SplitMix64 increment

/// Hash of two words, for keyed per-item randomness.
inline uint64_t hash64(uint64_t a, uint64_t b) { return mix64(mix64(a + kGolden) ^ (b + kGolden)); }

/// Draw number i of the SplitMix64 stream seeded with key: one mix, for per-pixel noise.
inline uint64_t stream_bits(uint64_t key, uint64_t i) { return mix64(key + (i + 1) * kGolden); }

/// Uniform in [0, 1) from the top 24 bits (exactly representable as float).
inline float unit_float(uint64_t bits) {
  constexpr float kInv24 = 1.0f / 16777216.0f;  // 2^-24
  return static_cast<float>(bits >> 40) * kInv24;
}

/// Approximately standard-normal sample from 64 random bits: the sum of four 16-bit uniforms
/// (Irwin-Hall), centred and scaled to unit variance; bounded at +-sqrt(12) = 3.46 sigma.
inline float normal_from_bits(uint64_t bits) {
  constexpr float kMask = 65535.0f;
  constexpr float kScale = 1.7320508f / kMask;  // sqrt(3) / 65535: variance of the sum is 1/3
  const uint64_t s =
      (bits & 0xFFFF) + ((bits >> 16) & 0xFFFF) + ((bits >> 32) & 0xFFFF) + (bits >> 48);
  return (static_cast<float>(s) - 2.0f * kMask) * kScale;
}

/// Approximately unit-variance sample number i (0, 1 or 2) from 64 random bits: the sum of two
/// 10-bit uniforms (triangular), centred and scaled; bounded at +-sqrt(6) = 2.45 sigma.
inline float triangular_from_bits(uint64_t bits, int i) {
  constexpr float kMask = 1023.0f;
  constexpr float kScale = 2.4494897f / kMask;  // sqrt(6) / 1023: variance of the sum is 1/6
  const uint64_t s = ((bits >> (20 * i)) & 0x3FF) + ((bits >> (20 * i + 10)) & 0x3FF);
  return (static_cast<float>(s) - kMask) * kScale;
}

/// Sequential generator (SplitMix64).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  uint64_t next_u64() {
    state_ += kGolden;
    return mix64(state_);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n), n > 0.
  int below(int n) { return static_cast<int>(uniform() * n); }

 private:
  uint64_t state_;
};

}  // namespace splatmap::synthetic
