// Integrators against systems with closed-form solutions, at their order of accuracy.
#include <catch2/catch.hpp>
#include <cmath>

#include "mpc/model/integrator.hpp"

using namespace mpc;

namespace {
// Harmonic oscillator x'' = −ω² x: energy ½v² + ½ω²x² is conserved, x(t) = cos(ω t).
const double kOmega = 2.0;
void oscillator(double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
  d(0) = x(1);
  d(1) = -kOmega * kOmega * x(0);
}
}  // namespace

TEST_CASE("RK4 is fourth order on the harmonic oscillator", "[integrator][rk4]") {
  Rk4 rk(2);
  double prev_err = 0;
  for (int steps : {50, 100, 200}) {
    Eigen::VectorXd x(2);
    x << 1, 0;
    rk.integrate(oscillator, 0.0, 3.0, x, steps);
    const double err = std::abs(x(0) - std::cos(kOmega * 3.0)) + std::abs(x(1) + kOmega * std::sin(kOmega * 3.0));
    if (prev_err > 0) CHECK(prev_err / err == Approx(16.0).epsilon(0.15));  // halving h: error / 2^4
    prev_err = err;
  }
}

TEST_CASE("RK45 meets its tolerance on exponential decay and conserves oscillator energy", "[integrator][rk45]") {
  const double lambda = -3.0;
  const OdeRhs decay = [&](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
    d = lambda * x;
  };
  for (double rtol : {1e-4, 1e-7, 1e-10}) {
    Rk45Settings s;
    s.rtol = rtol;
    s.atol = rtol * 1e-3;
    Rk45 rk(1, s);
    Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 2.0);
    const auto& st = rk.integrate(decay, 0.0, 2.0, x);
    CHECK(st.ok);
    const double exact = 2.0 * std::exp(lambda * 2.0);
    CHECK(std::abs(x(0) - exact) / exact < 50 * rtol);
  }
  Rk45Settings s;
  s.rtol = 1e-9;
  s.atol = 1e-12;
  Rk45 rk(2, s);
  Eigen::VectorXd x(2);
  x << 1, 0;
  int total = 0;
  for (int k = 0; k < 100; ++k) total += rk.integrate(oscillator, 0.1 * k, 0.1 * (k + 1), x).accepted;
  const double energy = 0.5 * x(1) * x(1) + 0.5 * kOmega * kOmega * x(0) * x(0);
  CHECK(energy == Approx(0.5 * kOmega * kOmega).epsilon(1e-7));
  CHECK(x(0) == Approx(std::cos(kOmega * 10.0)).margin(1e-7));
  CHECK(total > 100);
}

TEST_CASE("RK45 takes fewer steps for looser tolerances", "[integrator][rk45]") {
  int prev = 1 << 30;
  for (double rtol : {1e-10, 1e-7, 1e-4}) {
    Rk45Settings s;
    s.rtol = rtol;
    s.atol = rtol;
    Rk45 rk(2, s);
    Eigen::VectorXd x(2);
    x << 1, 0;
    const int steps = rk.integrate(oscillator, 0.0, 10.0, x).accepted;
    CHECK(steps < prev);
    prev = steps;
  }
}
