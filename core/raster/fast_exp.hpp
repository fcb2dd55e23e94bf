#pragma once
// Vectorisable exp for non-positive arguments (the Gaussian falloff exp(-q / 2)): range reduction
// to 2^k * 2^f with f in [-0.5, 0.5] by the round-to-nearest bit trick, then a degree-6 Taylor
// polynomial of 2^f. Relative error about 2e-7 for x in [-20, 0]; plain float and int ops only, so
// GCC auto-vectorises it (SSE2 / NEON) and the result is the same on every run.

#include <algorithm>
#include <bit>
#include <cstdint>

namespace splatmap::raster {

/// 1.5 * 2^23: adding it rounds a float of magnitude < 2^22 to the nearest integer.
inline constexpr float kRoundMagic = 12582912.0f;
/// Arguments below this are clamped (2^k stays a normal float); exp(-80) is far below alpha_min.
inline constexpr float kExpMinArg = -80.0f;
inline constexpr float kLog2e = 1.44269504088896341f;
inline constexpr float kLn2 = 0.693147180559945309f;
inline constexpr int kFloatMantissaBits = 23;

/// exp(x) for x <= 0 (x > 0 is valid too up to about 80).
inline float exp_nonpositive(float x) {
  const float t = std::max(x, kExpMinArg) * kLog2e;
  const float r = t + kRoundMagic;
  const float k = r - kRoundMagic;
  const float y = (t - k) * kLn2;  // in [-ln2 / 2, ln2 / 2]
  // Taylor series of e^y to degree 6 (truncation error < 1.3e-7 on the interval), evaluated in
  // Estrin form: a dependency chain of 7 operations instead of Horner's 12, which is what
  // bounds the pixel loops.
  constexpr float c2 = 1.0f / 2.0f, c3 = 1.0f / 6.0f, c4 = 1.0f / 24.0f, c5 = 1.0f / 120.0f;
  constexpr float c6 = 1.0f / 720.0f;
  const float y2 = y * y;
  const float p = (1.0f + y) + y2 * ((c2 + c3 * y) + y2 * ((c4 + c5 * y) + c6 * y2));
  const int32_t ki = std::bit_cast<int32_t>(r) - std::bit_cast<int32_t>(kRoundMagic);
  return std::bit_cast<float>(std::bit_cast<int32_t>(p) + ki * (1 << kFloatMantissaBits));
}

}  // namespace splatmap::raster
