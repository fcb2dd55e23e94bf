#pragma once
// How much longer than in a release build tests wait for things to happen. Deadlines in tests are
// liveness bounds (a daemon must get there at all), never speed assertions: speed is measured in
// benchmarks. A build with sanitizers runs the pipeline tens of times slower (ASan: the pipeline
// tests 60x), so its deadlines and paced sleeps stretch by SPLATMAP_TEST_TIME_SCALE_DEFAULT (set by
// tests/CMakeLists.txt: 10 with sanitizers, else 1); the environment variable
// SPLATMAP_TEST_TIME_SCALE (a number >= 1) overrides it, e.g. under emulation.

#include <chrono>
#include <cstdint>
#include <cstdlib>

#ifndef SPLATMAP_TEST_TIME_SCALE_DEFAULT
#define SPLATMAP_TEST_TIME_SCALE_DEFAULT 1
#endif

namespace splatmap::test {

inline double time_scale() {
  static const double scale = [] {
    const char* env = std::getenv("SPLATMAP_TEST_TIME_SCALE");
    const double v = env != nullptr ? std::atof(env) : 0.0;
    return v >= 1.0 ? v : static_cast<double>(SPLATMAP_TEST_TIME_SCALE_DEFAULT);
  }();
  return scale;
}

/// `d` stretched by time_scale().
template <class Rep, class Period>
std::chrono::milliseconds scaled(std::chrono::duration<Rep, Period> d) {
  return std::chrono::milliseconds(
      static_cast<int64_t>(std::chrono::duration<double, std::milli>(d).count() * time_scale()));
}

}  // namespace splatmap::test
