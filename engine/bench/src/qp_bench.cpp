// QP sequence replay benchmark, optimality measures and the test-set runner.
#include "mpc/bench/qp_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <regex>
#include <tuple>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/sim/metrics.hpp"

namespace mpc {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double microseconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

void append_number(std::string& s, double v) {
  char buf[40];
  const int k = std::snprintf(buf, sizeof buf, "%.17g", v);
  s.append(buf, static_cast<std::size_t>(k));
}

/// ½ xᵀPx + qᵀx with P given as its upper triangle.
double objective_of(const SparseMatrix& P_upper, const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd& Px) {
  symmetric_upper_multiply(P_upper, x, Px);
  return 0.5 * x.dot(Px) + q.dot(x);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

SequenceBenchResult bench_qp_sequence(const QpSequence& seq, std::unique_ptr<QpSolver> solver, int repeats) {
  if (!solver) throw InputError("bench.solver", "no solver given");
  if (repeats < 1) throw InputError("bench.repeats", "must be >= 1, got " + std::to_string(repeats));
  const int K = seq.steps(), n = seq.n();
  SequenceBenchResult out;
  out.solver = solver->name();
  out.steps = K;
  out.repeats = repeats;
  out.per_step.resize(static_cast<std::size_t>(K));

  std::vector<double> setup_us(static_cast<std::size_t>(repeats));
  std::vector<double> us(static_cast<std::size_t>(K) * static_cast<std::size_t>(repeats));
  std::vector<double> iters(static_cast<std::size_t>(K));
  std::vector<unsigned char> failed(static_cast<std::size_t>(K), 0);
  Eigen::VectorXd Px(n);
  for (auto& s : out.per_step) s.x = Eigen::VectorXd::Zero(n);

  for (int r = 0; r < repeats; ++r) {
    // Each pass starts from a fresh setup, so every pass solves the same warm-start chain.
    const auto s0 = Clock::now();
    out.setup_status = solver->setup(seq.first);
    const auto s1 = Clock::now();
    setup_us[static_cast<std::size_t>(r)] = microseconds(s0, s1);
    if (out.setup_status == SolveStatus::invalid_input || out.setup_status == SolveStatus::non_convex) {
      for (auto& s : out.per_step) s.status = out.setup_status;
      out.failures = K;
      out.setup_us = setup_us[0];
      return out;
    }
    for (int k = 0; k < K; ++k) {
      const auto t0 = Clock::now();
      solver->update_q(seq.q.col(k));
      solver->update_bounds(seq.l.col(k), seq.u.col(k));
      const QpResult& res = solver->solve();
      const auto t1 = Clock::now();
      us[static_cast<std::size_t>(k) * static_cast<std::size_t>(repeats) + static_cast<std::size_t>(r)] =
          microseconds(t0, t1);
      if (!is_success(res.status)) failed[static_cast<std::size_t>(k)] = 1;
      if (r + 1 == repeats) {
        SequenceStep& s = out.per_step[static_cast<std::size_t>(k)];
        s.status = res.status;
        s.iterations = res.iterations;
        if (res.x.size() == n) s.x = res.x;
        s.objective = objective_of(seq.first.P, seq.q.col(k), s.x, Px);
        iters[static_cast<std::size_t>(k)] = res.iterations;
      }
    }
  }

  for (int k = 0; k < K; ++k) {
    const auto b = us.begin() + static_cast<std::ptrdiff_t>(k) * repeats;
    out.per_step[static_cast<std::size_t>(k)].us = percentile(std::vector<double>(b, b + repeats), 0.5);
    out.failures += failed[static_cast<std::size_t>(k)];
    if (out.per_step[static_cast<std::size_t>(k)].status == SolveStatus::solved_inaccurate) ++out.inaccurate;
    out.max_iter = std::max(out.max_iter, out.per_step[static_cast<std::size_t>(k)].iterations);
  }
  out.setup_us = percentile(setup_us, 0.5);
  out.median_us = percentile(us, 0.5);
  out.p90_us = percentile(us, 0.9);
  out.max_us = us.empty() ? 0.0 : *std::max_element(us.begin(), us.end());
  out.median_iter = iters.empty() ? 0.0 : percentile(iters, 0.5);
  return out;
}

void write_solutions_csv(const std::string& path, const std::vector<SequenceBenchResult>& results) {
  std::size_t n = 0;
  for (const auto& r : results)
    for (const auto& s : r.per_step) n = std::max(n, static_cast<std::size_t>(s.x.size()));
  std::string csv = "step,solver,status,iterations,us,objective";
  for (std::size_t i = 0; i < n; ++i) csv += ",x" + std::to_string(i);
  csv += '\n';
  for (const auto& r : results) {
    for (std::size_t k = 0; k < r.per_step.size(); ++k) {
      const SequenceStep& s = r.per_step[k];
      csv += std::to_string(k) + "," + r.solver + "," + to_string(s.status) + "," + std::to_string(s.iterations) + ",";
      append_number(csv, s.us);
      csv += ',';
      append_number(csv, s.objective);
      for (Eigen::Index i = 0; i < s.x.size(); ++i) {
        csv += ',';
        append_number(csv, s.x[i]);
      }
      csv += '\n';
    }
  }
  write_file_atomic(path, csv);
}

// -------------------------------------------------------------------------------------------------

OptimalityMeasures optimality_measures(const Qp& qp, const Eigen::Ref<const Eigen::VectorXd>& x,
                                       const Eigen::Ref<const Eigen::VectorXd>& y) {
  OptimalityMeasures out;
  if (x.size() != qp.n() || y.size() != qp.m()) {
    out.primal_residual = out.dual_residual = out.duality_gap = kInf;
    return out;
  }
  const Eigen::VectorXd Ax = qp.A * x;
  Eigen::VectorXd Px(qp.n());
  symmetric_upper_multiply(qp.P, x, Px);
  // r_p = ‖A x − proj_[l,u](A x)‖∞: how far A x lies outside [l, u].
  double rp = 0.0;
  for (Eigen::Index i = 0; i < Ax.size(); ++i) rp = std::max({rp, Ax[i] - qp.u[i], qp.l[i] - Ax[i]});
  // r_d = ‖P x + q + Aᵀ y‖∞.
  const Eigen::VectorXd grad = Px + qp.q + qp.A.transpose() * y;
  // r_g = |xᵀPx + qᵀx + uᵀy₊ + lᵀy₋| over finite bounds (the support function of [l, u] at y).
  double support = 0.0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    if (y[i] > 0.0 && qp.u[i] < kInfinity) support += qp.u[i] * y[i];
    if (y[i] < 0.0 && qp.l[i] > -kInfinity) support += qp.l[i] * y[i];
  }
  out.primal_residual = rp;
  out.dual_residual = grad.size() ? grad.lpNorm<Eigen::Infinity>() : 0.0;
  out.duality_gap = std::abs(x.dot(Px) + qp.q.dot(x) + support);
  if (!std::isfinite(out.primal_residual)) out.primal_residual = kInf;
  if (!std::isfinite(out.dual_residual)) out.dual_residual = kInf;
  if (!std::isfinite(out.duality_gap)) out.duality_gap = kInf;
  return out;
}

const char* to_string(ToleranceMode m) { return m == ToleranceMode::absolute ? "absolute" : "osqp-baseline"; }

SolverConfig solver_config_for_tolerance(const std::string& name, double eps, double time_limit, ToleranceMode mode) {
  SolverConfig cfg;
  cfg.name = name;
  const bool absolute = mode == ToleranceMode::absolute;
  // ADMM and IPM: eps_abs = eps with no relative part (absolute), or eps_abs = eps_rel = eps as
  // the OSQP baseline ran. ADMM gets the baseline's iteration limit (10000) in both modes.
  cfg.admm.eps_abs = eps;
  cfg.admm.eps_rel = absolute ? 0.0 : eps;
  cfg.admm.max_iter = 10000;
  cfg.admm.time_limit = time_limit;
  cfg.admm.polish = true;  // the absolute duality-gap criterion needs the polished digits
  cfg.ipm.eps_abs = eps;
  cfg.ipm.eps_rel = absolute ? 0.0 : eps;
  cfg.ipm.time_limit = time_limit;
  // The structured solvers (MPC problems only): their absolute tolerance and the time limit.
  cfg.riccati.eps_abs = eps;
  cfg.riccati.time_limit = time_limit;
  cfg.active_set.time_limit = time_limit;
  return cfg;
}

SolverMaker solver_maker(const std::string& name, ToleranceMode mode) {
  return [name, mode](double eps, double time_limit) {
    return make_solver(solver_config_for_tolerance(name, eps, time_limit, mode));
  };
}

bool TestsetResult::success_at(double tol) const {
  return error.empty() && status == SolveStatus::solved && prim_res <= tol && dual_res <= tol && gap <= tol;
}

TestsetResult solve_testset_problem(const QpSequence& seq, const std::string& solver_name, const SolverMaker& maker,
                                    double eps, double time_limit) {
  TestsetResult r;
  r.name = seq.name;
  r.solver = solver_name;
  r.n = seq.n();
  r.m = seq.m();
  r.eps = eps;
  r.prim_res = r.dual_res = r.gap = kInf;
  const auto t0 = Clock::now();
  std::unique_ptr<QpSolver> solver = maker(eps, time_limit);
  const SolveStatus st = solver->setup(seq.first);
  if (st == SolveStatus::invalid_input || st == SolveStatus::non_convex) {
    r.status = st;
    r.time_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return r;
  }
  const QpResult& res = solver->solve();
  const auto t1 = Clock::now();
  r.time_s = std::chrono::duration<double>(t1 - t0).count();
  r.status = res.status;
  r.iterations = res.iterations;
  if (res.x.size() == seq.n()) {
    r.objective = seq.first.objective(res.x) + seq.objective_constant;
    const OptimalityMeasures om = optimality_measures(seq.first, res.x, res.y);
    r.prim_res = om.primal_residual;
    r.dual_res = om.dual_residual;
    r.gap = om.duality_gap;
  }
  return r;
}

std::vector<TestsetProblem> list_testset(const std::string& dir, const std::string& filter, long long max_size) {
  if (!fs::is_directory(dir)) throw InputError(dir, "not a folder");
  std::regex re;
  try {
    re = std::regex(filter.empty() ? std::string(".*") : filter, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw InputError("--filter", "invalid regular expression '" + filter + "': " + e.what());
  }
  std::vector<TestsetProblem> out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_directory()) continue;
    const fs::path p = entry.path();
    if (!fs::exists(p / "P.mtx") || !fs::exists(p / "A.mtx")) continue;
    TestsetProblem t;
    t.name = p.filename().string();
    t.dir = p.string();
    if (!std::regex_search(t.name, re)) continue;
    try {
      std::tie(t.m, t.n) = read_matrix_market_size((p / "A.mtx").string());
    } catch (const InputError& e) {
      t.error = e.what();
    }
    if (t.error.empty() && max_size > 0 && t.n + t.m > max_size) continue;
    out.push_back(std::move(t));
  }
  std::sort(out.begin(), out.end(), [](const TestsetProblem& a, const TestsetProblem& b) { return a.name < b.name; });
  return out;
}

bool BaselineRow::success_at(double tol) const {
  return status == "solved" && std::abs(prim_res) <= tol && std::abs(dual_res) <= tol && std::abs(gap) <= tol;
}

std::vector<BaselineRow> read_osqp_baseline(const std::string& path) {
  const std::string text = read_file(path);
  std::vector<BaselineRow> out;
  std::map<std::string, std::size_t> col;
  const char* needed[] = {"problem", "eps", "status", "iter", "run_time", "obj", "prim_res", "dual_res", "duality_gap"};
  std::size_t b = 0;
  int line_no = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    std::string line = text.substr(b, e - b);
    b = e + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::size_t s = 0;
    for (;;) {
      const std::size_t c = line.find(',', s);
      f.push_back(line.substr(s, c == std::string::npos ? std::string::npos : c - s));
      if (c == std::string::npos) break;
      s = c + 1;
    }
    const std::string where = path + ":" + std::to_string(line_no);
    if (col.empty()) {
      for (std::size_t k = 0; k < f.size(); ++k) col[f[k]] = k;
      for (const char* name : needed)
        if (!col.count(name)) throw InputError(where, std::string("missing column '") + name + "'");
      continue;
    }
    if (f.size() < col.size())
      throw InputError(where, "expected " + std::to_string(col.size()) + " fields, got " + std::to_string(f.size()));
    auto num = [&](const char* name) {
      const std::string& v = f[col[name]];
      if (v.empty() || v == "nan" || v == "inf" || v == "None") return kInf;
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0')
        throw InputError(where, std::string(name) + ": '" + v + "' is not a number");
      return d;
    };
    BaselineRow r;
    r.problem = f[col["problem"]];
    r.status = f[col["status"]];
    r.eps = num("eps");
    const double it = num("iter");
    r.iterations = std::isfinite(it) ? static_cast<int>(it) : 0;
    r.run_time = num("run_time");
    r.objective = num("obj");
    r.prim_res = num("prim_res");
    r.dual_res = num("dual_res");
    r.gap = num("duality_gap");
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace mpc
