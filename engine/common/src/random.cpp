#include "mpc/common/random.hpp"

#include <cmath>
#include <numbers>

namespace mpc {

double GaussianRng::uniform() {
  // Top 53 bits → [0, 1), then 1 − that → (0, 1] (log-safe).
  return 1.0 - static_cast<double>(gen_() >> 11) * 0x1.0p-53;
}

double GaussianRng::normal() {
  if (have_cached_) {
    have_cached_ = false;
    return cached_;
  }
  const double u1 = uniform(), u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * std::numbers::pi * u2;
  cached_ = r * std::sin(a);
  have_cached_ = true;
  return r * std::cos(a);
}

}  // namespace mpc
