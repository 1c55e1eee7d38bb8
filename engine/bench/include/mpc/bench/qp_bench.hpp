#pragma once
// Benchmarks on QP files: replaying a QP sequence through a solver (setup once, then per step
// update_q, update_bounds, warm-started solve), and running a test set of single QPs (the
// Maros–Meszaros folder layout) with the qpbenchmark success criterion.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mpc/io/qp_io.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

// ------------------------------------------------------------------------------------------------
// QP sequence replay

struct SequenceStep {
  SolveStatus status = SolveStatus::unsolved;
  int iterations = 0;
  double us = 0.0;         ///< [µs], update + solve, median over the passes
  double objective = 0.0;  ///< ½ xᵀPx + q_kᵀx of the returned x (without the constant r)
  Eigen::VectorXd x;       ///< n, the returned x
};

struct SequenceBenchResult {
  std::string solver;
  SolveStatus setup_status = SolveStatus::unsolved;
  int steps = 0, repeats = 0;
  double setup_us = 0.0;                               ///< [µs], median over the passes
  double median_us = 0.0, p90_us = 0.0, max_us = 0.0;  ///< [µs], update + solve over all steps and passes
  double median_iter = 0.0;
  int max_iter = 0;
  int failures = 0;                    ///< steps whose status is not a success (is_success) in any pass
  int inaccurate = 0;                  ///< steps that ended solved_inaccurate (last pass)
  std::vector<SequenceStep> per_step;  ///< steps, from the last pass (us: median over passes)
};

/// Replays `seq` through `solver` `repeats` times (≥ 1). Each pass: setup(step 0) (timed), then
/// for every step k: update_q(q_k), update_bounds(l_k, u_k), solve() — warm-started from step
/// k − 1 — timed together with std::chrono::steady_clock. Statistics are over all passes.
SequenceBenchResult bench_qp_sequence(const QpSequence& seq, std::unique_ptr<QpSolver> solver, int repeats);

/// One CSV line per (result, step): step, solver, status, iterations, us, objective, x_0..x_{n-1}
/// (header first; numbers with 17 significant digits). Written atomically.
void write_solutions_csv(const std::string& path, const std::vector<SequenceBenchResult>& results);

// ------------------------------------------------------------------------------------------------
// Optimality measures and the test-set runner

/// qpbenchmark's optimality conditions for l ≤ A x ≤ u with y > 0 on upper bounds (qpsolvers'
/// Solution.primal_residual / dual_residual / duality_gap, written for this form):
///   primal residual r_p = ‖A x − proj_[l,u](A x)‖∞
///   dual residual   r_d = ‖P x + q + Aᵀ y‖∞
///   duality gap     r_g = |xᵀP x + qᵀx + Σ_{u_i finite} u_i max(y_i, 0) + Σ_{l_i finite} l_i min(y_i, 0)|
struct OptimalityMeasures {
  double primal_residual = 0.0;
  double dual_residual = 0.0;
  double duality_gap = 0.0;
};
OptimalityMeasures optimality_measures(const Qp& qp, const Eigen::Ref<const Eigen::VectorXd>& x,
                                       const Eigen::Ref<const Eigen::VectorXd>& y);

/// How a tolerance eps is given to a solver.
enum class ToleranceMode {
  absolute,       ///< the test-set criterion: eps_abs = eps, eps_rel = 0
  osqp_baseline,  ///< as osqp_baseline.csv was run: eps_abs = eps_rel = eps
};
const char* to_string(ToleranceMode m);

/// Settings for `name` at tolerance eps and time limit [s] (0 = none): ADMM and IPM eps_abs = eps,
/// eps_rel = 0 (absolute) or eps (osqp_baseline); ADMM max_iter 10000 (as the OSQP baseline);
/// Riccati eps_abs = eps; every solver's time_limit. Other settings keep their defaults.
SolverConfig solver_config_for_tolerance(const std::string& name, double eps, double time_limit, ToleranceMode mode);

/// Makes a solver for a tolerance and a time limit [s]; new solvers plug in through this.
using SolverMaker = std::function<std::unique_ptr<QpSolver>(double eps, double time_limit)>;
/// make_solver(solver_config_for_tolerance(name, eps, time_limit, mode)) (no MPC structure, so
/// not for the structured solvers: solver_needs_structure(name)).
SolverMaker solver_maker(const std::string& name, ToleranceMode mode = ToleranceMode::absolute);

struct TestsetResult {
  std::string name, solver;
  int n = 0, m = 0;
  double eps = 0.0;  ///< tolerance the solver was given
  SolveStatus status = SolveStatus::unsolved;
  int iterations = 0;
  double time_s = 0.0;                               ///< [s], setup + solve (wall clock)
  double objective = 0.0;                            ///< ½ xᵀPx + qᵀx + r
  double prim_res = 0.0, dual_res = 0.0, gap = 0.0;  ///< OptimalityMeasures
  std::string error;  ///< set if the problem could not be read (status then invalid_input)
  /// qpbenchmark's success: the solver says solved and r_p, r_d, r_g ≤ eps (absolute).
  bool success_at(double tol) const;
};

/// Solves seq's step 0 once with maker(eps, time_limit) and measures it.
TestsetResult solve_testset_problem(const QpSequence& seq, const std::string& solver_name, const SolverMaker& maker,
                                    double eps, double time_limit);

struct TestsetProblem {
  std::string name, dir;
  long long n = 0, m = 0;  ///< from A.mtx's size line (0 if it could not be read)
  std::string error;       ///< why A.mtx's size line could not be read; empty if it could
};
/// Sub-folders of `dir` holding a P.mtx and an A.mtx, sorted by name, whose name matches
/// `filter` (ECMAScript regex, searched; empty = all) and with n + m ≤ max_size (0 = no limit).
/// Sizes come from A.mtx's size line; a problem whose size line cannot be read is listed with
/// the message in `error` (whatever max_size), for the run to report as failed to load. Throws
/// InputError for a bad folder or regex.
std::vector<TestsetProblem> list_testset(const std::string& dir, const std::string& filter, long long max_size);

/// One row of an OSQP baseline file (osqp_baseline.csv).
struct BaselineRow {
  std::string problem, status;
  double eps = 0.0;
  int iterations = 0;
  double run_time = 0.0, objective = 0.0, prim_res = 0.0, dual_res = 0.0, gap = 0.0;
  bool success_at(double tol) const;  ///< status "solved" and |r_p|, |r_d|, |r_g| ≤ tol
};
/// Reads a baseline CSV by column name (problem, eps, status, iter, run_time, obj, prim_res,
/// dual_res, duality_gap). Throws InputError naming the file and line.
std::vector<BaselineRow> read_osqp_baseline(const std::string& path);

}  // namespace mpc
