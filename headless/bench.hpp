#pragma once
// `bench` suite: the paper's Table II cases (drone and Tumbller QP sequences at N = 10, 20, 40),
// the random MPC class (OSQP benchmark control problems) and the shipped sessions' closed loops,
// for every solver, against the reference solvers' published medians.
#include <cstdint>
#include <string>
#include <vector>

#include "commands.hpp"

namespace mpc::cli {

struct BenchSuiteArgs {
  /// all (table2 + random + sessions) | table2 | random | sessions
  std::string section = "all";
  std::vector<int> random_nx{10, 20, 40};  ///< random class sizes (nu = nx / 2)
  int random_horizon = 10;                 ///< N of the random class
  int random_steps = 50;                   ///< closed-loop steps replayed per random problem
  std::uint64_t seed = 1;                  ///< random class seed (problem and sequence)
};

struct BenchTraceArgs {
  bool on = false;  ///< --trace-iterations
  int step = 0;     ///< first traced control step
  int steps = 1;    ///< traced steps
};

/// `bench --trace-iterations`: for each session (default the Tumbller sine session) and solver
/// (default the session's own, with its settings), the per-iteration record of control steps
/// [step, step + steps) of the session's closed loop, one table per step.
int cmd_bench_trace(const BenchArgs& a, const BenchTraceArgs& t);

/// `bench plants`: each compiled robot against its equation-written twin (tumbller_sine vs
/// tumbller_equations): the plant's RK4 integration alone and the whole closed loop, interleaved,
/// medians and the ratio.
int cmd_bench_plants(const BenchArgs& a);

/// Runs the suite sections with `a`'s sessions (sessions section; default every sessions/*.yaml),
/// solvers (default all), horizons (Table II) and repeats (timed passes, plus one warm-up).
int cmd_bench_suite(const BenchArgs& a, const BenchSuiteArgs& s);

}  // namespace mpc::cli
