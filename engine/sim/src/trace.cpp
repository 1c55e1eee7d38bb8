#include "mpc/sim/trace.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <iomanip>

#include "mpc/common/error.hpp"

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

void Trace::keep_first(int n) {
  n = std::clamp(n, 0, steps());
  t.conservativeResize(n);
  for (Eigen::MatrixXd* m : {&x, &x_hat, &u, &outputs, &x_ref, &pred_x, &pred_u}) m->conservativeResize(m->rows(), n);
  status.resize(static_cast<std::size_t>(n));
  iterations.conservativeResize(n);
  solve_us.conservativeResize(n);
  fallback.resize(static_cast<std::size_t>(n));
  dropped.resize(static_cast<std::size_t>(n));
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

namespace {

/// The shortest text that reads back to the same double.
void put_number(std::ostream& out, double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.write(buf.data(), r.ptr - buf.data());
}

std::string step_range(int steps) {
  return steps > 0 ? "0.." + std::to_string(steps - 1) + " (the run has " + std::to_string(steps) + " control steps)"
                   : "none (the run has no control step)";
}

}  // namespace

void Trace::write_plans_csv(std::ostream& out, const std::vector<int>& which) const {
  for (int k : which)
    if (k < 0 || k >= steps())
      throw InputError("--plan-steps",
                       "step " + std::to_string(k) + " is out of range; expected " + step_range(steps()));
  out << "step,t,stage,t_stage";
  for (const auto& n : state_names) out << ',' << n;
  for (const auto& n : input_names) out << ',' << n;
  out << '\n';
  const auto write_step = [&](int k) {
    const auto q = predicted_states(k);
    const auto u = predicted_inputs(k);
    for (int j = 0; j <= horizon; ++j) {
      out << k << ',';
      put_number(out, t(k));
      out << ',' << j << ',';
      put_number(out, t(k) + j * dt);
      for (int i = 0; i < nx; ++i) {
        out << ',';
        put_number(out, q(i, j));
      }
      for (int i = 0; i < nu; ++i) {
        out << ',';
        if (j < horizon) put_number(out, u(i, j));
      }
      out << '\n';
    }
  };
  if (which.empty()) {
    for (int k = 0; k < steps(); ++k) write_step(k);
  } else {
    for (int k : which) write_step(k);
  }
}

std::vector<int> parse_step_list(const std::string& text, int steps, const std::string& where) {
  std::vector<int> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    std::string item = text.substr(pos, comma - pos);
    const auto first = item.find_first_not_of(" \t"), last = item.find_last_not_of(" \t");
    item = first == std::string::npos ? "" : item.substr(first, last - first + 1);
    long long k = -1;
    const auto r = std::from_chars(item.data(), item.data() + item.size(), k);
    if (item.empty() || r.ec != std::errc{} || r.ptr != item.data() + item.size())
      throw InputError(where, "expected comma-separated control steps in " + step_range(steps) + ", got '" + item +
                                  "' in '" + text + "'");
    if (k < 0 || k >= steps)
      throw InputError(where, "step " + item + " is out of range; expected " + step_range(steps));
    out.push_back(static_cast<int>(k));
    pos = comma + 1;
  }
  return out;
}

}  // namespace mpc
