#include "mpc/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mpc/common/text.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

namespace {

/// State i's scale: the largest of 1, |x0|, |reference| over the run and its finite bounds.
double state_scale(const Trace& tr, const MpcProblem& p, int i) {
  double s = 1.0;
  if (tr.steps() > 0 && std::isfinite(tr.x(i, 0))) s = std::max(s, std::abs(tr.x(i, 0)));
  for (int k = 0; k < tr.steps(); ++k)
    if (std::isfinite(tr.x_ref(i, k))) s = std::max(s, std::abs(tr.x_ref(i, k)));
  for (const double b : {p.x_min(i), p.x_max(i)})
    if (std::abs(b) < kInfinity) s = std::max(s, std::abs(b));
  return s;
}

/// The first state to diverge (non-finite or past kDivergenceFactor times its scale), if any.
void add_divergence(const Trace& tr, const MpcProblem& p, std::vector<std::string>& failures) {
  std::vector<double> scales(static_cast<std::size_t>(tr.nx));
  for (int i = 0; i < tr.nx; ++i) scales[static_cast<std::size_t>(i)] = state_scale(tr, p, i);
  for (int k = 0; k < tr.steps(); ++k) {
    for (int i = 0; i < tr.nx; ++i) {
      const double v = tr.x(i, k), scale = scales[static_cast<std::size_t>(i)];
      if (std::isfinite(v) && std::abs(v) <= kDivergenceFactor * scale) continue;
      const std::string& name = tr.state_names[static_cast<std::size_t>(i)];
      failures.push_back(std::isfinite(v)
                             ? format_text("the state diverged: |%s| reached %.3g at t = %.4g s, over %.0e "
                                           "times its scale %.3g",
                                           name.c_str(), std::abs(v), tr.t(k), kDivergenceFactor, scale)
                             : format_text("the state diverged: %s became %s at t = %.4g s", name.c_str(),
                                           std::isnan(v) ? "NaN" : "infinite", tr.t(k)));
      return;
    }
  }
}

}  // namespace

Metrics compute_metrics(const Trace& tr, const MpcProblem& p) {
  constexpr double kTol = 1e-6;
  Metrics m;
  m.state_names = tr.state_names;
  m.input_names = tr.input_names;
  m.steps = tr.steps();
  const int nx = tr.nx, nu = tr.nu, S = tr.steps();
  m.rmse = Eigen::VectorXd::Zero(nx);
  m.max_abs_error = Eigen::VectorXd::Zero(nx);
  m.max_abs_u = Eigen::VectorXd::Zero(nu);
  m.estimation_rmse = Eigen::VectorXd::Zero(nx);
  const bool have_x_hat = tr.x_hat.rows() == nx && tr.x_hat.cols() == S;
  std::vector<double> us, its;
  for (int k = 0; k < S; ++k) {
    const Eigen::VectorXd e = tr.x.col(k) - tr.x_ref.col(k);
    m.rmse += e.cwiseAbs2();
    m.max_abs_error = m.max_abs_error.cwiseMax(e.cwiseAbs());
    m.max_abs_u = m.max_abs_u.cwiseMax(tr.u.col(k).cwiseAbs());
    if (have_x_hat) m.estimation_rmse += (tr.x.col(k) - tr.x_hat.col(k)).cwiseAbs2();
    if (static_cast<std::size_t>(k) < tr.dropped.size() && tr.dropped[static_cast<std::size_t>(k)]) ++m.dropped_samples;
    double sv = 0, iv = 0;
    for (int i = 0; i < nx; ++i) sv = std::max({sv, tr.x(i, k) - p.x_max(i), p.x_min(i) - tr.x(i, k)});
    for (int i = 0; i < nu; ++i) iv = std::max({iv, tr.u(i, k) - p.u_max(i), p.u_min(i) - tr.u(i, k)});
    if (sv > kTol) ++m.state_violations;
    if (iv > kTol) ++m.input_violations;
    m.max_state_violation = std::max(m.max_state_violation, sv);
    m.max_input_violation = std::max(m.max_input_violation, iv);
    if (tr.fallback[k]) ++m.fallbacks;
    if (!is_success(tr.status[k])) ++m.failed_solves;
    us.push_back(tr.solve_us(k));
    its.push_back(tr.iterations(k));
  }
  if (S > 0) {
    m.rmse = (m.rmse / S).cwiseSqrt();
    m.estimation_rmse = (m.estimation_rmse / S).cwiseSqrt();
  }
  m.solve_us_median = percentile(us, 0.5);
  m.solve_us_p99 = percentile(us, 0.99);
  m.solve_us_max = us.empty() ? 0.0 : *std::max_element(us.begin(), us.end());
  m.iterations_median = percentile(its, 0.5);
  m.iterations_max = S ? tr.iterations.maxCoeff() : 0;
  if (m.failed_solves > 0)
    m.failures.push_back(
        format_text("%d of %d solves failed (%d steps used the fallback input)", m.failed_solves, S, m.fallbacks));
  add_divergence(tr, p, m.failures);
  return m;
}

namespace {

nlohmann::ordered_json metrics_json(const Metrics& m) {
  nlohmann::ordered_json j;
  j["steps"] = m.steps;
  for (std::size_t i = 0; i < m.state_names.size(); ++i) {
    j["rmse"][m.state_names[i]] = m.rmse(i);
    j["max_abs_error"][m.state_names[i]] = m.max_abs_error(i);
  }
  for (std::size_t i = 0; i < m.state_names.size() && static_cast<Eigen::Index>(i) < m.estimation_rmse.size(); ++i)
    j["estimation_rmse"][m.state_names[i]] = m.estimation_rmse(i);
  for (std::size_t i = 0; i < m.input_names.size(); ++i) j["max_abs_u"][m.input_names[i]] = m.max_abs_u(i);
  j["constraint_violations"] = {{"state_steps", m.state_violations},
                                {"state_max", m.max_state_violation},
                                {"input_steps", m.input_violations},
                                {"input_max", m.max_input_violation}};
  j["dropped_samples"] = m.dropped_samples;
  j["fallbacks"] = m.fallbacks;
  j["failed_solves"] = m.failed_solves;
  j["solve_time_us"] = {{"median", m.solve_us_median}, {"p99", m.solve_us_p99}, {"max", m.solve_us_max}};
  j["iterations"] = {{"median", m.iterations_median}, {"max", m.iterations_max}};
  j["failures"] = m.failures;
  return j;
}

}  // namespace

std::string metrics_to_json(const Metrics& m) { return metrics_json(m).dump(2); }

std::string metrics_to_json(const Metrics& m, const Trace& trace, int plan_step) {
  nlohmann::ordered_json j = metrics_json(m);
  if (plan_step < 0 || plan_step >= trace.steps()) return j.dump(2);
  const auto q = trace.predicted_states(plan_step);
  const auto u = trace.predicted_inputs(plan_step);
  nlohmann::ordered_json states = nlohmann::ordered_json::array(), inputs = nlohmann::ordered_json::array();
  for (int k = 0; k <= trace.horizon; ++k) {
    states.push_back(std::vector<double>(q.col(k).data(), q.col(k).data() + trace.nx));
    if (k < trace.horizon) inputs.push_back(std::vector<double>(u.col(k).data(), u.col(k).data() + trace.nu));
  }
  j["plan"] = {{"step", plan_step},
               {"t", trace.t(plan_step)},
               {"dt", trace.dt},
               {"states", states},
               {"inputs", inputs},
               {"state_names", trace.state_names},
               {"input_names", trace.input_names}};
  return j.dump(2);
}

std::string metrics_table(const Metrics& m) {
  std::ostringstream o;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-14s %12s %12s %12s\n", "state", "rmse", "max |err|", "est. rmse");
  o << buf;
  for (std::size_t i = 0; i < m.state_names.size(); ++i) {
    const double est = static_cast<Eigen::Index>(i) < m.estimation_rmse.size() ? m.estimation_rmse(i) : 0.0;
    std::snprintf(buf, sizeof buf, "%-14s %12.5g %12.5g %12.5g\n", m.state_names[i].c_str(), m.rmse(i),
                  m.max_abs_error(i), est);
    o << buf;
  }
  std::snprintf(buf, sizeof buf, "%-14s %12s\n", "input", "max |u|");
  o << buf;
  for (std::size_t i = 0; i < m.input_names.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%-14s %12.5g\n", m.input_names[i].c_str(), m.max_abs_u(i));
    o << buf;
  }
  std::snprintf(buf, sizeof buf,
                "steps %d | state violations %d (max %.3g) | input violations %d (max %.3g) | fallbacks %d | "
                "failed solves %d | dropped samples %d\n",
                m.steps, m.state_violations, m.max_state_violation, m.input_violations, m.max_input_violation,
                m.fallbacks, m.failed_solves, m.dropped_samples);
  o << buf;
  std::snprintf(buf, sizeof buf, "solve time [us] median %.1f  p99 %.1f  max %.1f | iterations median %.0f  max %d\n",
                m.solve_us_median, m.solve_us_p99, m.solve_us_max, m.iterations_median, m.iterations_max);
  o << buf;
  for (const std::string& f : m.failures) o << "FAILED: " << f << "\n";
  return o.str();
}

}  // namespace mpc
