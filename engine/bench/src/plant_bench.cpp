// Interleaved timing of two plants' RK4 integration (plant_bench.hpp).
#include "mpc/bench/plant_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/model/integrator.hpp"

namespace mpc {
namespace {

/// One run: `steps` held-input periods of RK4; returns the time [ms] and leaves the state in x.
double integrate_run(const Plant& plant, const Eigen::VectorXd& x0, double amplitude, const PlantSpeedSettings& s,
                     Rk4& rk4, Eigen::VectorXd& x, Eigen::VectorXd& u) {
  x = x0;
  const auto f = [&](double t, const Eigen::Ref<const Eigen::VectorXd>& xs, Eigen::Ref<Eigen::VectorXd> xdot) {
    plant.dynamics(t, xs, u, xdot);
  };
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < s.steps; ++k) {
    u.setConstant(amplitude * std::sin(k * s.dt));
    rk4.integrate_steps(f, k * s.dt, s.dt / s.substeps, s.substeps, x);
  }
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

PlantSpeed compare_plant_speed(const Plant& a, const Plant& b, const Eigen::VectorXd& x0, double amplitude,
                               const PlantSpeedSettings& s) {
  if (a.nx() != b.nx() || a.nu() != b.nu() || x0.size() != a.nx())
    throw InputError("bench.plants", "the two plants and the initial state must have the same sizes");
  if (s.steps < 1 || s.substeps < 1 || s.repeats < 1 || !(s.dt > 0))
    throw InputError("bench.plants", "steps, substeps and repeats must be >= 1 and dt > 0");
  Rk4 rk4(a.nx());
  Eigen::VectorXd xa(a.nx()), xb(b.nx()), u(a.nu());
  integrate_run(a, x0, amplitude, s, rk4, xa, u);  // warm-up (and the tape's first call per thread)
  integrate_run(b, x0, amplitude, s, rk4, xb, u);
  std::vector<double> ta, tb;
  for (int r = 0; r < s.repeats; ++r) {
    ta.push_back(integrate_run(a, x0, amplitude, s, rk4, xa, u));
    tb.push_back(integrate_run(b, x0, amplitude, s, rk4, xb, u));
  }
  PlantSpeed out;
  out.a_median_ms = median(ta);
  out.b_median_ms = median(tb);
  out.final_difference = (xa - xb).cwiseAbs().maxCoeff();
  return out;
}

}  // namespace mpc
