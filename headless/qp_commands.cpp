// `qp-dump`, `bench --qp-dir` and `testset`: QP files in and out, solver tables out.
#include "qp_commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "exit_codes.hpp"
#include "mpc/bench/qp_bench.hpp"
#include "mpc/common/error.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/metrics.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc::cli {
namespace {

namespace fs = std::filesystem;

void check_solver_names(const std::vector<std::string>& solvers) {
  if (solvers.empty()) throw InputError("--solver", "give at least one solver");
  const auto known = solver_names();
  for (const auto& s : solvers) {
    if (std::find(known.begin(), known.end(), s) != known.end()) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw InputError("--solver", "unknown solver '" + s + "'; known: " + list);
  }
}

/// Median of a list (0 if empty).
double median(const std::vector<double>& v) { return v.empty() ? 0.0 : percentile(v, 0.5); }

/// "1e-06" style for tolerances.
std::string eps_str(double e) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0e", e);
  return buf;
}

}  // namespace

int cmd_qp_dump(const QpDumpArgs& a) {
  const Session s = load_session(a.session);
  const QpSequence seq = record_qp_sequence(s, a.steps);
  write_qp_sequence(a.dir, seq);
  std::printf("qp-dump: %s -> %s: %d steps, n = %d, m = %d, nnz(P upper) = %lld, nnz(A) = %lld\n", a.session.c_str(),
              a.dir.c_str(), seq.steps(), seq.n(), seq.m(), static_cast<long long>(seq.first.P.nonZeros()),
              static_cast<long long>(seq.first.A.nonZeros()));
  return 0;
}

int cmd_qp_bench(const QpBenchArgs& a) {
  check_solver_names(a.solvers);
  if (a.repeats < 1) throw InputError("--repeats", "must be >= 1, got " + std::to_string(a.repeats));
  if (a.eps < 0) throw InputError("--eps", "must be >= 0 (0 = solver default)");
  const QpSequence seq = load_qp_sequence(a.dir);
  std::printf("bench: %s (%s): n = %d, m = %d, nnz(P upper) = %lld, nnz(A) = %lld, %d steps, %d repeats%s\n",
              a.dir.c_str(), seq.name.c_str(), seq.n(), seq.m(), static_cast<long long>(seq.first.P.nonZeros()),
              static_cast<long long>(seq.first.A.nonZeros()), seq.steps(), a.repeats,
              a.eps > 0 ? (", eps " + eps_str(a.eps)).c_str() : ", default tolerances");
  std::printf("%-12s %11s %11s %11s %11s %9s %9s %9s\n", "solver", "setup [us]", "median [us]", "p90 [us]", "max [us]",
              "iter med", "iter max", "failures");
  std::vector<SequenceBenchResult> results;
  for (const auto& name : a.solvers) {
    if (solver_needs_structure(name)) {
      std::printf("%-12s needs the MPC problem's structure, which a QP folder does not carry: skipped\n", name.c_str());
      continue;
    }
    SolverConfig cfg;
    cfg.name = name;
    if (a.eps > 0) {
      cfg.admm.eps_abs = cfg.admm.eps_rel = a.eps;
      cfg.ipm.eps_abs = cfg.ipm.eps_rel = a.eps;
    }
    SequenceBenchResult r = bench_qp_sequence(seq, make_solver(cfg), a.repeats);
    r.solver = name;
    std::printf("%-12s %11.1f %11.1f %11.1f %11.1f %9.0f %9d %9d", name.c_str(), r.setup_us, r.median_us, r.p90_us,
                r.max_us, r.median_iter, r.max_iter, r.failures);
    if (r.setup_status == SolveStatus::invalid_input || r.setup_status == SolveStatus::non_convex)
      std::printf("  (setup: %s)", to_string(r.setup_status));
    else if (r.inaccurate > 0)
      std::printf("  (%d solved inaccurate)", r.inaccurate);
    std::printf("\n");
    results.push_back(std::move(r));
  }
  std::printf("Times are update_q + update_bounds + warm-started solve per step; failures = steps not solved.\n");
  if (!a.solutions.empty()) {
    write_solutions_csv(a.solutions, results);
    std::printf("solutions: %s\n", a.solutions.c_str());
  }
  int failures = 0;
  for (const auto& r : results) failures += r.failures;
  return failures > 0 ? kExitRunFailed : kExitOk;
}

namespace {

ToleranceMode tolerance_mode(const TestsetArgs& a) {
  check_solver_names(a.solvers);
  if (a.eps.empty()) throw InputError("--eps", "give at least one tolerance");
  for (double e : a.eps)
    if (!(e > 0)) throw InputError("--eps", "tolerances must be > 0");
  if (!(a.time_limit >= 0)) throw InputError("--time-limit", "must be >= 0 (0 = none)");
  if (a.tolerance == "absolute") return ToleranceMode::absolute;
  if (a.tolerance == "osqp-baseline") return ToleranceMode::osqp_baseline;
  throw InputError("--tolerance", "expected 'absolute' or 'osqp-baseline', got '" + a.tolerance + "'");
}

/// The solvers that take a general QP (the structured ones are skipped with a note).
std::vector<std::string> general_solvers(const std::vector<std::string>& names) {
  std::vector<std::string> solvers;
  for (const auto& name : names) {
    if (solver_needs_structure(name))
      std::printf("%s needs an MPC problem's structure, which a test-set QP does not have: skipped\n", name.c_str());
    else
      solvers.push_back(name);
  }
  if (solvers.empty()) throw InputError("--solver", "no solver that takes a general QP (e.g. admm, ipm)");
  return solvers;
}

void print_testset_row(const TestsetResult& r, const std::string& solver, double eps) {
  std::printf("%-10s %7d %7d %-8s %6s %-18s %8d %10.4g %16.9g %9.2e %9.2e %9.2e %s\n", r.name.c_str(), r.n, r.m,
              solver.c_str(), eps_str(eps).c_str(), to_string(r.status), r.iterations, r.time_s, r.objective,
              r.prim_res, r.dual_res, r.gap, r.success_at(eps) ? "yes" : "no");
  std::fflush(stdout);
}

/// The problem's QP, or why it could not be read (its size line, then the whole folder).
std::string load_testset_problem(const TestsetProblem& p, QpSequence& seq) {
  if (!p.error.empty()) return p.error;
  try {
    seq = load_qp_sequence(p.dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

/// The result of every solver and tolerance for a problem that failed to load: a failure.
TestsetResult failed_to_load(const TestsetProblem& p, const std::string& solver, double eps, const std::string& error) {
  TestsetResult r;
  r.name = p.name;
  r.solver = solver;
  r.n = static_cast<int>(p.n);
  r.m = static_cast<int>(p.m);
  r.eps = eps;
  r.status = SolveStatus::invalid_input;
  r.error = error;
  return r;
}

/// One solve per problem, solver and tolerance. A problem that does not load is one row
/// "failed to load: <message>" (printed with or without --verbose) and a failed result for
/// every solver and tolerance; the run goes on. `names` collects the problems' names.
std::vector<TestsetResult> solve_testset(const TestsetArgs& a, const std::vector<TestsetProblem>& problems,
                                         const std::vector<std::string>& solvers, ToleranceMode mode,
                                         std::set<std::string>& names) {
  std::vector<TestsetResult> results;
  for (const auto& p : problems) {
    QpSequence seq;
    const std::string error = load_testset_problem(p, seq);
    names.insert(p.name);
    if (!error.empty()) {
      std::printf("%-10s failed to load: %s\n", p.name.c_str(), error.c_str());
      std::fflush(stdout);
    }
    for (const auto& solver : solvers) {
      const SolverMaker maker = solver_maker(solver, mode);
      for (double eps : a.eps) {
        if (!error.empty()) {
          results.push_back(failed_to_load(p, solver, eps, error));
          continue;
        }
        TestsetResult r = solve_testset_problem(seq, solver, maker, eps, a.time_limit);
        r.name = p.name;
        if (a.verbose) print_testset_row(r, solver, eps);
        results.push_back(std::move(r));
      }
    }
  }
  return results;
}

/// Success rate and status counts per solver and tolerance.
void print_testset_summary(const std::vector<TestsetResult>& results, const std::vector<std::string>& solvers,
                           const std::vector<double>& tolerances) {
  std::printf("\n%-8s %6s %9s %8s %7s %7s %7s %7s %7s %7s %7s %7s %18s\n", "solver", "eps", "success", "rate", "solved",
              "inacc.", "maxit", "timeout", "p.inf", "d.inf", "other", "unread", "median time [s]");
  for (const auto& solver : solvers)
    for (double eps : tolerances) {
      int total = 0, success = 0, solved = 0, inaccurate = 0, maxit = 0, timeout = 0, pinf = 0, dinf = 0, other = 0;
      int unread = 0;
      std::vector<double> times;
      for (const auto& r : results) {
        if (r.solver != solver || r.eps != eps) continue;
        ++total;
        if (r.success_at(eps)) {
          ++success;
          times.push_back(r.time_s);
        }
        if (!r.error.empty()) {
          ++unread;
          continue;
        }
        switch (r.status) {
          case SolveStatus::solved:
            ++solved;
            break;
          case SolveStatus::solved_inaccurate:
            ++inaccurate;
            break;
          case SolveStatus::max_iterations:
            ++maxit;
            break;
          case SolveStatus::time_limit:
            ++timeout;
            break;
          case SolveStatus::primal_infeasible:
            ++pinf;
            break;
          case SolveStatus::dual_infeasible:
            ++dinf;
            break;
          default:
            ++other;
            break;
        }
      }
      std::printf("%-8s %6s %4d/%-4d %7.1f%% %7d %7d %7d %7d %7d %7d %7d %7d %18.4g\n", solver.c_str(),
                  eps_str(eps).c_str(), success, total, total ? 100.0 * success / total : 0.0, solved, inaccurate,
                  maxit, timeout, pinf, dinf, other, unread, median(times));
    }
  std::printf(
      "success = status solved and primal residual, dual residual and duality gap all <= eps (absolute,\n"
      "as qpbenchmark counts); median time over the successes (setup + solve); unread = failed to load\n"
      "(a failure; its row above says why).\n");
}

/// The OSQP baseline of the folder (the Maros–Meszaros set ships one) on the same problems, with
/// our tolerances' criteria applied to OSQP's results. Nothing when the folder has none.
void print_osqp_baseline(const std::string& dir, const std::set<std::string>& names,
                         const std::vector<double>& tolerances) {
  const fs::path baseline = fs::path(dir) / "osqp_baseline.csv";
  if (!fs::exists(baseline)) return;
  const auto rows = read_osqp_baseline(baseline.string());
  std::set<double> base_eps;
  for (const auto& b : rows) base_eps.insert(b.eps);
  for (double be : base_eps) {
    int count = 0, solved = 0;
    std::map<double, int> meets;
    std::vector<double> times;
    for (const auto& b : rows) {
      if (b.eps != be || !names.count(b.problem)) continue;
      ++count;
      if (b.status == "solved") {
        ++solved;
        times.push_back(b.run_time);
      }
      for (double e : tolerances) meets[e] += b.success_at(e) ? 1 : 0;
    }
    if (count == 0) continue;
    std::printf(
        "OSQP 1.0.0 baseline at eps_abs = eps_rel = %s on these %d problems: solved %d, median run time "
        "(solved) %.4g s; meets the criterion at",
        eps_str(be).c_str(), count, solved, median(times));
    for (double e : tolerances) std::printf(" %s: %d", eps_str(e).c_str(), meets[e]);
    std::printf("\n");
  }
  std::printf(
      "(OSQP ran with polishing, max_iter 10000, 10 s limit; use --tolerance osqp-baseline --eps 1e-4 1e-6 "
      "to give our solvers the same tolerances.)\n");
}

}  // namespace

int cmd_testset(const TestsetArgs& a) {
  const ToleranceMode mode = tolerance_mode(a);
  const std::vector<std::string> solvers = general_solvers(a.solvers);
  const auto problems = list_testset(a.dir, a.filter, a.max_size);
  std::printf("testset: %s: %zu problems%s%s, time limit %.3g s per solve, tolerance mode %s\n", a.dir.c_str(),
              problems.size(), a.filter.empty() ? "" : (" matching /" + a.filter + "/").c_str(),
              a.max_size > 0 ? (" with n + m <= " + std::to_string(a.max_size)).c_str() : "", a.time_limit,
              to_string(mode));
  if (problems.empty()) return kExitOk;
  if (a.verbose)
    std::printf("%-10s %7s %7s %-8s %6s %-18s %8s %10s %16s %9s %9s %9s %s\n", "problem", "n", "m", "solver", "eps",
                "status", "iter", "time [s]", "objective", "prim res", "dual res", "gap", "ok");
  std::set<std::string> names;
  const std::vector<TestsetResult> results = solve_testset(a, problems, solvers, mode, names);
  print_testset_summary(results, solvers, a.eps);
  std::set<std::string> unread;
  for (const auto& r : results)
    if (!r.error.empty()) unread.insert(r.name);
  if (!unread.empty()) std::printf("%zu of %zu problems failed to load.\n", unread.size(), problems.size());
  print_osqp_baseline(a.dir, names, a.eps);
  // A problem that did not load is a failed run, not bad input: the others were solved.
  return unread.empty() ? kExitOk : kExitRunFailed;
}

}  // namespace mpc::cli
