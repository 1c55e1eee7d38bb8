#include "scenario_warnings.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "mpc/common/text.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/session/limits.hpp"

namespace mpc {
namespace {

/// Hard state bounds hold from q_1 on: a start outside them may make the first QPs infeasible.
void warn_initial_state_outside_bounds(Scenario& s) {
  const MpcProblem& p = s.problem;
  for (int i = 0; i < p.nx(); ++i) {
    const double x = s.x0(i);
    if (x >= p.x_min(i) && x <= p.x_max(i)) continue;
    s.warnings.push_back(
        format_text("simulation.initial_state: %s = %g starts outside its bounds [%g, %g]; the MPC must "
                    "bring it inside in one step or its first QPs are infeasible (the fallback then "
                    "acts)",
                    s.robot->state_names[static_cast<std::size_t>(i)].c_str(), x, p.x_min(i), p.x_max(i)));
  }
}

/// One named number: "controller.Q[2] (theta)".
struct Named {
  std::string key;
  double value = 0;
};

/// The smallest and the largest by magnitude of `values`, if they are further apart than
/// RunLimits::max_ratio: "<what> controller.R[0] (F) = 1e-08 and controller.Q[0] (x) = 1e+06 ...".
void warn_ratio(const std::vector<Named>& values, const char* what, const char* fix, Scenario& s) {
  const Named* lo = nullptr;
  const Named* hi = nullptr;
  for (const Named& v : values) {
    if (!lo || std::abs(v.value) < std::abs(lo->value)) lo = &v;
    if (!hi || std::abs(v.value) > std::abs(hi->value)) hi = &v;
  }
  if (!lo || !hi) return;
  const double ratio = std::abs(hi->value) / std::abs(lo->value);
  if (!(ratio > run_limits().max_ratio)) return;
  s.warnings.push_back(
      format_text("%s %s = %g and %s = %g are %.1e apart, beyond the %.0e double precision resolves "
                  "in a solve: expect inaccurate or failed solves; %s",
                  what, lo->key.c_str(), lo->value, hi->key.c_str(), hi->value, ratio, run_limits().max_ratio, fix));
}

/// The positive diagonal entries of a weight, each named by key and state or input.
void add_weights(const Eigen::MatrixXd& w, const char* key, const std::vector<std::string>& names,
                 std::vector<Named>& out) {
  for (Eigen::Index i = 0; i < w.rows() && i < static_cast<Eigen::Index>(names.size()); ++i)
    if (w(i, i) > 0)
      out.push_back(
          {std::string(key) + "[" + std::to_string(i) + "] (" + names[static_cast<std::size_t>(i)] + ")", w(i, i)});
}

/// The finite non-zero bounds (|b| < kInfinity), each named by key and state or input.
void add_bounds(const Eigen::VectorXd& b, const char* key, const std::vector<std::string>& names,
                std::vector<Named>& out) {
  for (Eigen::Index i = 0; i < b.size() && i < static_cast<Eigen::Index>(names.size()); ++i)
    if (b(i) != 0 && std::abs(b(i)) < kInfinity)
      out.push_back(
          {std::string(key) + "[" + std::to_string(i) + "] (" + names[static_cast<std::size_t>(i)] + ")", b(i)});
}

void warn_weight_and_bound_ratios(Scenario& s) {
  const MpcProblem& p = s.problem;
  const std::vector<std::string>& xn = s.robot->state_names;
  const std::vector<std::string>& un = s.robot->input_names;
  std::vector<Named> weights, bounds;
  add_weights(p.Q, "controller.Q", xn, weights);
  add_weights(p.QN, "controller.QN", xn, weights);
  add_weights(p.R, "controller.R", un, weights);
  warn_ratio(weights, "the weights", "bring them closer (or rescale the units of the states and inputs)", s);
  add_bounds(p.x_min, "controller.bounds.state_min", xn, bounds);
  add_bounds(p.x_max, "controller.bounds.state_max", xn, bounds);
  add_bounds(p.u_min, "controller.bounds.input_min", un, bounds);
  add_bounds(p.u_max, "controller.bounds.input_max", un, bounds);
  warn_ratio(bounds, "the bounds", "rescale the units of the states and inputs", s);
}

/// An input whose bounds are equal cannot be used by the controller.
void warn_fixed_inputs(Scenario& s) {
  const MpcProblem& p = s.problem;
  for (int i = 0; i < p.nu(); ++i) {
    if (p.u_min(i) != p.u_max(i)) continue;
    s.warnings.push_back(
        format_text("controller.bounds: input %s is fixed at %g (input_min[%d] = input_max[%d]): the "
                    "controller cannot act through it; widen its bounds or remove it from the model",
                    s.robot->input_names[static_cast<std::size_t>(i)].c_str(), p.u_min(i), i, i));
  }
}

void warn_unstable_tuning(Scenario& s) {
  const MpcProblem& p = s.problem;
  if (s.unconstrained_radius >= 1.0) {
    s.warnings.push_back(
        format_text("the unconstrained MPC loop has spectral radius %.4f >= 1: it diverges even with no "
                    "constraint active. Raise the terminal weight QN (a QN smaller than Q is a known "
                    "cause) or lengthen the horizon.",
                    s.unconstrained_radius));
  }
  if ((p.QN - p.Q).diagonal().minCoeff() < 0)
    s.warnings.emplace_back(
        "QN has a diagonal entry below Q's: a terminal weight smaller than the stage weight "
        "often destabilises short horizons.");
}

}  // namespace

void add_tuning_warnings(Scenario& s) {
  warn_initial_state_outside_bounds(s);
  warn_weight_and_bound_ratios(s);
  warn_fixed_inputs(s);
  warn_unstable_tuning(s);
}

}  // namespace mpc
