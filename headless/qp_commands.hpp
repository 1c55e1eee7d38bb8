#pragma once
// mpcstudio-headless commands on QP files: `qp-dump` (record a session's QPs), `bench --qp-dir`
// (replay a QP sequence through solvers) and `testset` (a folder of single QPs, e.g. the
// Maros–Meszaros set, with the qpbenchmark success criterion).
#include <string>
#include <vector>

namespace mpc::cli {

struct QpDumpArgs {
  std::string session;  ///< session YAML
  std::string dir;      ///< output folder (created)
  int steps = 0;        ///< control steps to record, 0 = the whole run
};
int cmd_qp_dump(const QpDumpArgs& a);

struct QpBenchArgs {
  std::string dir;                           ///< QP sequence folder
  std::vector<std::string> solvers{"admm"};  ///< solver names (make_solver)
  std::string solutions;                     ///< CSV of per-step solutions, empty = none
  int repeats = 5;                           ///< passes over the sequence (≥ 1)
  double eps = 0.0;                          ///< solver tolerance (abs = rel), 0 = solver default
};
/// Exit code 0, or kExitRunFailed if a step was not solved by some solver. A folder that does not
/// load (a bad value in any step's column included) is bad input: InputError, nothing is run.
int cmd_qp_bench(const QpBenchArgs& a);

struct TestsetArgs {
  std::string dir;  ///< folder of problem folders
  std::vector<std::string> solvers{"admm"};
  double time_limit = 10.0;             ///< [s] per solve
  std::vector<double> eps{1e-6, 1e-9};  ///< tolerances: each is one solve per problem and the criterion
  std::string filter;                   ///< regex on the problem name (searched), empty = all
  long long max_size = 0;               ///< skip problems with n + m above this, 0 = no limit
  std::string tolerance = "absolute";   ///< absolute | osqp-baseline (how eps is given to the solver)
  bool verbose = false;                 ///< one row per problem and tolerance
};
/// A problem that does not load (its size line, or the folder) is a row "failed to load:
/// <message>" and a failure in the summary; the run goes on. Exit code 0, or kExitRunFailed if
/// a problem failed to load.
int cmd_testset(const TestsetArgs& a);

}  // namespace mpc::cli
