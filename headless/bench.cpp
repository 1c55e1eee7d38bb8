// `bench`: the solver suite (Table II QP sequences, the random MPC class, the shipped sessions'
// closed loops) against reference medians, and closed-loop solve times and whole-run
// re-simulation times as medians and ratios.
#include "bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "mpc/bench/estimation_bench.hpp"
#include "mpc/bench/iteration_trace.hpp"
#include "mpc/bench/plant_bench.hpp"
#include "mpc/bench/qp_bench.hpp"
#include "mpc/bench/random_mpc.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/log.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/linalg/kernels.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/metrics.hpp"
#include "mpc/solvers/solver_factory.hpp"
#include "session_catalog.hpp"

namespace mpc::cli {
namespace {

constexpr double kFrameBudgetMs = 16.0;  // re-simulation must fit in one GUI frame

/// A shipped file ("sessions/..."): here, else beside the installed or built executable.
std::string shipped(const std::string& rel) { return gui::resolve_session_path(rel); }

struct Row {
  double solve_med, solve_p99, iter_med, iter_max, run_med, rebuild_med;
  int steps, failed;
};

Row measure(const Session& s, int repeats) {
  std::vector<double> solve_us, iters, run_ms, rebuild_ms;
  Row row{};
  for (int r = 0; r <= repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const Scenario sc = build_scenario(s);
    Simulator sim(sc);
    const auto t1 = std::chrono::steady_clock::now();
    const Trace& tr = sim.run();
    const auto t2 = std::chrono::steady_clock::now();
    if (r == 0) continue;  // warm-up: caches, page faults
    row.steps = tr.steps();
    for (int k = 0; k < tr.steps(); ++k) {
      solve_us.push_back(tr.solve_us(k));
      iters.push_back(tr.iterations(k));
      if (!is_success(tr.status[k])) ++row.failed;
    }
    run_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    rebuild_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
  }
  row.solve_med = percentile(solve_us, 0.5);
  row.solve_p99 = percentile(solve_us, 0.99);
  row.iter_med = percentile(iters, 0.5);
  row.iter_max = percentile(iters, 1.0);
  row.run_med = percentile(run_ms, 0.5);
  row.rebuild_med = percentile(rebuild_ms, 0.5);
  row.failed /= repeats;
  return row;
}

// ------------------------------------------------------------------------------------------------
// Suite: QP sequences replayed per solver, against the reference solvers' medians

/// Median solve times [µs] of the reference solvers: OSQP (eps 1e-4), HPIPM, qpOASES.
struct Targets {
  double osqp = 0, hpipm = 0, qpoases = 0;
};

/// The paper's Table II (drone, Tumbller at N = 10, 20, 40).
std::optional<Targets> table2_targets(const std::string& system, int N) {
  const int i = N == 10 ? 0 : N == 20 ? 1 : N == 40 ? 2 : -1;
  if (i < 0) return std::nullopt;
  static const Targets drone[3] = {{51, 33, 5.3}, {101, 63, 15}, {203, 122, 61}};
  static const Targets tumbller[3] = {{27, 20, 1.9}, {54, 40, 4.2}, {103, 73, 11}};
  if (system == "drone") return drone[i];
  if (system == "tumbller") return tumbller[i];
  return std::nullopt;
}

/// The OSQP benchmark's random control class (nu = nx / 2, N = 10).
std::optional<Targets> random_targets(int nx, int nu, int N) {
  if (N != 10 || nu != nx / 2) return std::nullopt;
  if (nx == 10) return Targets{295, 100, 45};
  if (nx == 20) return Targets{927, 281, 184};
  if (nx == 40) return Targets{5218, 1070, 1647};
  return std::nullopt;
}

/// A solver's goal [µs]: admm ≤ ½ OSQP, riccati ≤ HPIPM, active-set ≤ qpOASES (ipm: none).
std::optional<double> goal_us(const std::string& solver, const std::optional<Targets>& t) {
  if (!t) return std::nullopt;
  if (solver == "admm") return 0.5 * t->osqp;
  if (solver == "riccati") return t->hpipm;
  if (solver == "active-set") return t->qpoases;
  return std::nullopt;
}

/// Suite settings: ADMM at the OSQP benchmark tolerance (eps_abs = eps_rel = 1e-4), every
/// other solver at its defaults.
SolverConfig suite_config(const std::string& name) {
  SolverConfig c;
  c.name = name;
  c.admm.eps_abs = 1e-4;
  c.admm.eps_rel = 1e-4;
  return c;
}

/// Relative objective accuracy each goal is measured at (the targets): admm 1e-4,
/// riccati 1e-8, active-set 1e-9; the IPM has no goal (its error is only reported).
std::optional<double> accuracy_goal(const std::string& solver) {
  if (solver == "admm") return 1e-4;
  if (solver == "riccati") return 1e-8;
  if (solver == "active-set") return 1e-9;
  return std::nullopt;
}

/// Reference objectives of a sequence: the sparse IPM at eps_abs = 1e-10 (cold every step),
/// independent of the structured solvers it checks; steps it does not solve fall back to the
/// active set (replayed only when there are such steps).
std::vector<double> reference_objectives(const QpSequence& seq, const MpcProblem& problem) {
  SolverConfig ipm;
  ipm.name = "ipm";
  ipm.ipm.eps_abs = 1e-10;
  ipm.ipm.eps_rel = 0.0;
  const SequenceBenchResult a = bench_qp_sequence(seq, make_solver(ipm, &problem), 1);
  std::vector<double> ref(static_cast<std::size_t>(seq.steps()), 0.0);
  bool all_solved = true;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    ref[k] = a.per_step[k].objective;
    all_solved = all_solved && a.per_step[k].status == SolveStatus::solved;
  }
  if (all_solved) return ref;
  SolverConfig as;
  as.name = "active-set";
  const SequenceBenchResult b = bench_qp_sequence(seq, make_solver(as, &problem), 1);
  for (std::size_t k = 0; k < ref.size(); ++k) {
    if (a.per_step[k].status != SolveStatus::solved) ref[k] = b.per_step[k].objective;
  }
  return ref;
}

struct ReplayStats {
  int steps = 0;
  double setup_us = 0, med_us = 0, p90_us = 0, p99_us = 0, max_us = 0;  ///< over all steps and passes
  double iter_med = 0;
  int iter_max = 0;
  int failures = 0;          ///< steps that failed in any pass
  double max_rel_error = 0;  ///< max over steps of |f − f_ref| / max(1, |f_ref|) (last pass)
  int inaccurate = 0;        ///< steps above the solver's accuracy goal (last pass)
};

/// One warm-up pass, then `repeats` timed passes of bench_qp_sequence (each a fresh solver:
/// setup, then warm-started update + solve per step).
ReplayStats replay(const QpSequence& seq, const SolverConfig& config, const MpcProblem& problem, int repeats,
                   const std::vector<double>& reference) {
  ReplayStats st;
  const std::optional<double> tol = accuracy_goal(config.name);
  st.steps = seq.steps();
  std::vector<double> setup, us, iters;
  std::vector<unsigned char> failed(static_cast<std::size_t>(seq.steps()), 0);
  for (int r = 0; r <= repeats; ++r) {
    const SequenceBenchResult b = bench_qp_sequence(seq, make_solver(config, &problem), 1);
    if (r == 0) continue;
    setup.push_back(b.setup_us);
    for (std::size_t k = 0; k < b.per_step.size(); ++k) {
      const SequenceStep& step = b.per_step[k];
      us.push_back(step.us);
      if (!is_success(step.status)) failed[k] = 1;
      if (r == repeats) {
        iters.push_back(step.iterations);
        const double err = std::abs(step.objective - reference[k]) / std::max(1.0, std::abs(reference[k]));
        st.max_rel_error = std::max(st.max_rel_error, err);
        if (tol && !(err <= *tol)) ++st.inaccurate;
      }
    }
  }
  st.setup_us = percentile(setup, 0.5);
  st.med_us = percentile(us, 0.5);
  st.p90_us = percentile(us, 0.9);
  st.p99_us = percentile(us, 0.99);
  st.max_us = percentile(us, 1.0);
  st.iter_med = percentile(iters, 0.5);
  st.iter_max = static_cast<int>(percentile(iters, 1.0));
  for (const unsigned char f : failed) st.failures += f;
  return st;
}

struct GoalCount {
  int met = 0, not_met = 0;
};

void print_replay_header() {
  std::printf("%-9s %-11s %4s %6s %10s %9s %9s %9s %9s %7s %7s %5s %8s %5s %9s %7s  %s\n", "case", "solver", "N",
              "steps", "setup[us]", "med[us]", "p90[us]", "p99[us]", "max[us]", "it med", "it max", "fail", "err max",
              "inacc", "goal[us]", "ratio", "goal");
}

void print_replay_row(const std::string& label, const std::string& solver, int N, const ReplayStats& r,
                      const std::optional<double>& goal, GoalCount& count) {
  std::printf("%-9s %-11s %4d %6d %10.1f %9.1f %9.1f %9.1f %9.1f %7.0f %7d %5d %8.1e %5d", label.c_str(),
              solver.c_str(), N, r.steps, r.setup_us, r.med_us, r.p90_us, r.p99_us, r.max_us, r.iter_med, r.iter_max,
              r.failures, r.max_rel_error, r.inaccurate);
  if (goal) {
    const bool met = r.med_us <= *goal && r.failures == 0 && r.inaccurate == 0;
    (met ? count.met : count.not_met) += 1;
    std::printf(" %9.1f %7.2f  %s\n", *goal, r.med_us / *goal, met ? "met" : "not met");
  } else {
    std::printf(" %9s %7s  %s\n", "-", "-", "-");
  }
}

std::vector<std::string> suite_solvers(const BenchArgs& a) { return a.solvers.empty() ? solver_names() : a.solvers; }

void table2_section(const BenchArgs& a, GoalCount& count) {
  struct System {
    const char* key;
    const char* file;
  };
  const System systems[] = {{"drone", "sessions/drone_step.yaml"}, {"tumbller", "sessions/tumbller_sine.yaml"}};
  std::printf(
      "\nTable II cases: the states and reference windows of each session's own closed loop (its horizon "
      "and solver), the QP posed at horizon N there, replayed per solver (the same states for every N: "
      "the Tumbller weights do not stabilize the loop at N = 10)\n");
  print_replay_header();
  for (const System& sys : systems) {
    const Session base = load_session(shipped(sys.file));
    for (const int N : a.horizons) {
      Session s = base;
      s.controller.horizon = N;
      const QpSequence seq = record_qp_sequence(base, 0, N);
      const Scenario sc = build_scenario(s);
      const std::vector<double> ref = reference_objectives(seq, sc.problem);
      for (const auto& solver : suite_solvers(a))
        print_replay_row(sys.key, solver, N, replay(seq, suite_config(solver), sc.problem, a.repeats, ref),
                         goal_us(solver, table2_targets(sys.key, N)), count);
    }
  }
}

void random_section(const BenchArgs& a, const BenchSuiteArgs& s, GoalCount& count) {
  std::printf(
      "\nRandom MPC class (OSQP benchmark control problems: A = I + 0.1 randn with rho(A) <= %.2f, "
      "QN from the DARE, boxes binding), seed %llu, N = %d, %d closed-loop steps replayed per solver\n",
      kRandomMpcSpectralRadius, static_cast<unsigned long long>(s.seed), s.random_horizon, s.random_steps);
  std::vector<MpcProblem> problems;
  std::vector<QpSequence> sequences;
  for (const int nx : s.random_nx) {
    const auto t0 = std::chrono::steady_clock::now();
    problems.push_back(random_mpc_problem(nx, std::max(1, nx / 2), s.random_horizon, s.seed));
    RandomMpcSequenceInfo info;
    sequences.push_back(random_mpc_sequence(problems.back(), s.random_steps, s.seed, &info));
    const auto t1 = std::chrono::steady_clock::now();
    const QpSequence& seq = sequences.back();
    std::printf("%s: n %d, m %d, %d steps (%d rescaled to make a box active), generated in %.0f ms\n", seq.name.c_str(),
                seq.n(), seq.m(), seq.steps(), info.kicks, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  print_replay_header();
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const MpcProblem& p = problems[i];
    const std::vector<double> ref = reference_objectives(sequences[i], p);
    for (const auto& solver : suite_solvers(a))
      print_replay_row("nx" + std::to_string(p.nx()), solver, s.random_horizon,
                       replay(sequences[i], suite_config(solver), p, a.repeats, ref),
                       goal_us(solver, random_targets(p.nx(), p.nu(), s.random_horizon)), count);
  }
}

std::vector<std::string> shipped_sessions() {
  std::vector<std::string> out;
  const std::string dir = shipped("sessions");
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".yaml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

void sessions_section(const BenchArgs& a) {
  std::vector<std::string> paths = a.sessions.empty() ? shipped_sessions() : a.sessions;
  std::printf(
      "\nClosed loop: whole-session re-simulation (median of %d repeats after a warm-up) with the "
      "session's horizon%s\n",
      a.repeats, a.solvers.empty() ? " and solver" : "");
  std::printf("%-24s %-11s %4s %6s %13s %16s %13s %13s %9s %9s %6s\n", "session", "solver", "N", "steps",
              "run med [ms]", "rebuild+run[ms]", "solve med[us]", "solve p99[us]", "iter med", "iter max", "failed");
  for (const auto& path : paths) {
    const Session base = load_session(path);
    const std::vector<std::string> solvers =
        a.solvers.empty() ? std::vector<std::string>{base.controller.solver.name} : a.solvers;
    const std::string stem = std::filesystem::path(path).stem().string();
    for (const auto& solver : solvers) {
      Session s = base;
      s.controller.solver.name = solver;
      const Row r = measure(s, a.repeats);
      std::printf("%-24s %-11s %4d %6d %13.2f %16.2f %13.1f %13.1f %9.0f %9.0f %6d\n", stem.c_str(), solver.c_str(),
                  s.controller.horizon, r.steps, r.run_med, r.rebuild_med, r.solve_med, r.solve_p99, r.iter_med,
                  r.iter_max, r.failed);
    }
  }
}

/// Scenario warnings repeat for every rebuild: show each distinct one once.
void warn_once() {
  static std::vector<std::string> seen;
  set_log_sink([](LogLevel, const std::string& msg) {
    if (std::find(seen.begin(), seen.end(), msg) != seen.end()) return;
    seen.push_back(msg);
    std::fprintf(stderr, "warning: %s\n", msg.c_str());
  });
}

}  // namespace

int cmd_bench(const BenchArgs& a) {
  // Scenario warnings repeat for every rebuild: show each distinct one once.
  std::vector<std::string> seen;
  set_log_sink([&seen](LogLevel, const std::string& msg) {
    if (std::find(seen.begin(), seen.end(), msg) != seen.end()) return;
    seen.push_back(msg);
    std::fprintf(stderr, "warning: %s\n", msg.c_str());
  });
  std::vector<std::string> paths = a.sessions;
  if (paths.empty()) paths = {shipped("sessions/tumbller_sine.yaml"), shipped("sessions/drone_step.yaml")};
  std::printf(
      "bench: closed-loop replays, %d timed repeats each (plus one warm-up); times are update+solve per "
      "step and whole re-simulation; dense kernels %s\n",
      a.repeats, dense_kernels_name());
  for (const auto& path : paths) {
    const Session base = load_session(path);
    std::vector<std::string> solvers = a.solvers;
    if (solvers.empty()) solvers = solver_names();
    std::printf("\n%s (%s): %.1f s at dt %.3g s, %s plant\n", base.name.c_str(), path.c_str(), base.simulation.duration,
                base.controller.dt, base.simulation.plant.c_str());
    std::printf("%-11s %4s %6s %13s %13s %9s %9s %6s %13s %16s %9s %9s\n", "solver", "N", "steps", "solve med[us]",
                "solve p99[us]", "iter med", "iter max", "failed", "run med [ms]", "rebuild+run[ms]", "/ 16 ms",
                "/ first");
    for (const int N : a.horizons) {
      double first = 0;
      for (const auto& solver : solvers) {
        Session s = base;
        s.controller.horizon = N;
        s.controller.solver.name = solver;
        const Row r = measure(s, a.repeats);
        if (first == 0) first = r.solve_med;
        std::printf("%-11s %4d %6d %13.1f %13.1f %9.0f %9.0f %6d %13.2f %16.2f %9.2f %9.2f\n", solver.c_str(), N,
                    r.steps, r.solve_med, r.solve_p99, r.iter_med, r.iter_max, r.failed, r.run_med, r.rebuild_med,
                    r.rebuild_med / kFrameBudgetMs, r.solve_med / first);
      }
    }
  }
  std::printf(
      "\n'/ 16 ms': median rebuild+run over the one-frame budget for live tuning (< 1 is live). "
      "'/ first': median solve time over the first solver's at the same N.\n");
  return 0;
}

int cmd_bench_suite(const BenchArgs& a, const BenchSuiteArgs& s) {
  if (a.repeats < 1) throw InputError("bench.repeats", "must be >= 1, got " + std::to_string(a.repeats));
  if (s.random_steps < 1) throw InputError("bench.random_steps", "must be >= 1, got " + std::to_string(s.random_steps));
  warn_once();
  const bool all = s.section == "all";
  std::printf(
      "bench suite: %d timed repeats each (plus one warm-up), dense kernels %s. Replay rows: setup, then "
      "per step update_q + update_bounds + warm-started solve [us]; admm at eps_abs = eps_rel = 1e-4, the "
      "other solvers at their defaults.\n",
      a.repeats, dense_kernels_name());
  std::printf(
      "Goals (median update+solve): admm <= 1/2 OSQP (eps 1e-4), riccati <= HPIPM, active-set <= qpOASES; "
      "'ratio' = median / goal; a goal with failures is not met.\n"
      "Accuracy: 'err max' = max relative objective error |f - f_ref| / max(1, |f_ref|) against the sparse "
      "IPM at eps_abs 1e-10; 'inacc' = steps above the goal's accuracy (admm 1e-4, riccati 1e-8, "
      "active-set 1e-9), and a goal with inaccurate steps is not met either.\n");
  GoalCount count;
  if (all || s.section == "table2") table2_section(a, count);
  if (all || s.section == "random") random_section(a, s, count);
  if (all || s.section == "sessions") sessions_section(a);
  if (count.met + count.not_met > 0)
    std::printf("\ngoals: %d met, %d not met (of %d rows with a goal)\n", count.met, count.not_met,
                count.met + count.not_met);
  return 0;
}

int cmd_bench_plants(const BenchArgs& a) {
  if (a.repeats < 1) throw InputError("bench.repeats", "must be >= 1, got " + std::to_string(a.repeats));
  warn_once();
  struct Twin {
    const char* compiled;
    const char* equations;
  };
  const Twin twins[] = {{"sessions/tumbller_sine.yaml", "sessions/tumbller_equations.yaml"}};
  std::printf(
      "bench plants: a compiled robot against the same robot written as equations, %d timed repeats each "
      "(plus one warm-up), interleaved. 'plant': RK4 integration alone (1000 periods of 10 steps, the same "
      "held inputs); 'closed loop': the whole session re-simulated on the nonlinear plant.\n",
      a.repeats);
  std::printf("%-22s %-12s %14s %14s %8s %12s\n", "robot", "what", "compiled [ms]", "equations [ms]", "ratio",
              "max |dx|");
  for (const Twin& t : twins) {
    Session compiled = load_session(shipped(t.compiled));
    const Session equations = load_session(shipped(t.equations));
    compiled.simulation.plant = equations.simulation.plant;
    const Scenario a_sc = build_scenario(compiled), b_sc = build_scenario(equations);
    PlantSpeedSettings ps;
    ps.repeats = a.repeats;
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(a_sc.problem.nx());
    x0(x0.size() > 2 ? 2 : 0) = 0.1;
    const PlantSpeed p = compare_plant_speed(*a_sc.plant, *b_sc.plant, x0, 0.5, ps);
    const std::string robot = std::filesystem::path(t.compiled).stem().string();
    std::printf("%-22s %-12s %14.3f %14.3f %8.2f %12.2e\n", robot.c_str(), "plant", p.a_median_ms, p.b_median_ms,
                p.ratio(), p.final_difference);
    std::vector<double> ta, tb;
    for (int r = 0; r <= a.repeats; ++r) {
      const Row ra = measure(compiled, 1), rb = measure(equations, 1);
      if (r == 0) continue;
      ta.push_back(ra.run_med);
      tb.push_back(rb.run_med);
    }
    std::sort(ta.begin(), ta.end());
    std::sort(tb.begin(), tb.end());
    const double ma = ta[ta.size() / 2], mb = tb[tb.size() / 2];
    std::printf("%-22s %-12s %14.3f %14.3f %8.2f %12s\n", robot.c_str(), "closed loop", ma, mb, mb / ma, "-");
  }
  std::printf("\n'ratio' = equations / compiled (median times).\n");
  return 0;
}

int cmd_bench_trace(const BenchArgs& a, const BenchTraceArgs& t) {
  if (t.step < 0) throw InputError("bench.trace_step", "must be >= 0, got " + std::to_string(t.step));
  if (t.steps < 1) throw InputError("bench.trace_steps", "must be >= 1, got " + std::to_string(t.steps));
  warn_once();
  const std::vector<std::string> paths =
      a.sessions.empty() ? std::vector<std::string>{shipped("sessions/tumbller_sine.yaml")} : a.sessions;
  for (const auto& path : paths) {
    const Session session = load_session(path);
    const std::vector<std::string> solvers =
        a.solvers.empty() ? std::vector<std::string>{session.controller.solver.name} : a.solvers;
    for (const auto& solver : solvers) {
      std::printf("\n%s (%s), solver %s, control steps %d..%d of the closed loop (warm-started as it ran)\n",
                  session.name.c_str(), path.c_str(), solver.c_str(), t.step, t.step + t.steps - 1);
      for (const TracedStep& s : trace_session_iterations(session, solver, t.step, t.steps)) {
        std::printf("%s\n%s", format_step_summary(s).c_str(), format_iteration_table(s).c_str());
      }
    }
  }
  return 0;
}

int cmd_bench_estimation() {
  std::printf("%s\n%s", format_tilt_bench(run_tilt_bench()).c_str(), format_table3(run_table3()).c_str());
  return 0;
}

}  // namespace mpc::cli
