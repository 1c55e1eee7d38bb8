#include "mpc/sim/trace.hpp"

#include <iomanip>

namespace mpc {

void Trace::resize(int steps, int nx_, int nu_, int N, int n_out_) {
  nx = nx_;
  nu = nu_;
  n_out = n_out_;
  horizon = N;
  t.resize(steps);
  x.resize(nx, steps);
  x_hat.resize(nx, steps);
  u.resize(nu, steps);
  outputs.resize(n_out, steps);
  x_ref.resize(nx, steps);
  pred_x.resize(nx * (N + 1), steps);
  pred_u.resize(nu * N, steps);
  status.resize(steps);
  iterations.resize(steps);
  solve_us.resize(steps);
  fallback.resize(steps);
  dropped.resize(steps);
}

void Trace::write_csv(std::ostream& out) const {
  out << "t";
  for (const auto& n : state_names) out << ",x." << n;
  for (const auto& n : state_names) out << ",x_hat." << n;
  for (const auto& n : state_names) out << ",ref." << n;
  for (const auto& n : input_names) out << ",u." << n;
  for (const auto& n : output_names) out << ",out." << n;
  out << ",status,iterations,solve_us,fallback,dropped\n";
  out << std::setprecision(10);
  for (int k = 0; k < steps(); ++k) {
    out << t(k);
    for (int i = 0; i < nx; ++i) out << ',' << x(i, k);
    for (int i = 0; i < nx; ++i) out << ',' << x_hat(i, k);
    for (int i = 0; i < nx; ++i) out << ',' << x_ref(i, k);
    for (int i = 0; i < nu; ++i) out << ',' << u(i, k);
    for (int i = 0; i < n_out; ++i) out << ',' << outputs(i, k);
    out << ',' << to_string(status[k]) << ',' << iterations(k) << ',' << solve_us(k) << ','
        << static_cast<int>(fallback[k]) << ',' << (k < static_cast<int>(dropped.size()) ? int{dropped[k]} : 0) << '\n';
  }
}

}  // namespace mpc
