#pragma once
// Wall-clock timing of engine work (solver setup and solve times, time limits).
#include <chrono>

namespace mpc {

using SteadyClock = std::chrono::steady_clock;

/// Seconds from t0 to now on the steady clock.
inline double seconds_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

}  // namespace mpc
