#pragma once
// Wall-time measurement for budgets and per-stage timings (steady clock, milliseconds).

#include <chrono>

namespace splatmap {

using SteadyClock = std::chrono::steady_clock;

/// Milliseconds elapsed since t0.
inline double ms_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}

}  // namespace splatmap
