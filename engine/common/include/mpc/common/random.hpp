#pragma once
// The project's one source of random numbers: seeded, so every simulation, benchmark and test
// that draws from it is reproducible bit for bit for a build.
#include <cstdint>
#include <random>

namespace mpc {

/// Standard normal samples: std::mt19937_64 → uniform (0, 1] from the top 53 bits →
/// Box–Muller pairs (z0 = r cos 2πu₂, z1 = r sin 2πu₂, r = sqrt(−2 ln u₁)).
class GaussianRng {
 public:
  explicit GaussianRng(std::uint64_t seed) : gen_(seed) {}
  double normal();
  double uniform();  ///< in (0, 1]

 private:
  std::mt19937_64 gen_;
  double cached_ = 0.0;
  bool have_cached_ = false;
};

}  // namespace mpc
