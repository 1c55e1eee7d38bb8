// mpcstudio-headless: replay sessions, benchmark, export and render without a display.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "bench.hpp"
#include "commands.hpp"
#include "qp_commands.hpp"
#include "replay_commands.hpp"
#include "sweep.hpp"
#include "mpc/error.hpp"
#include "mpc/kernels.hpp"
#include "mpc/log.hpp"
#include "mpc/version.hpp"

int main(int argc, char** argv) {
  using namespace mpc::cli;
  CLI::App app{"MPC Studio headless: run sessions, benchmark solvers, export controllers, render plots"};
  app.set_version_flag("--version", [] {
    return std::string("mpcstudio-headless ") + mpc::kVersion + " (dense kernels " + mpc::dense_kernels_name() + ")";
  });
  app.require_subcommand(1);

  RunArgs run;
  auto* c_run = app.add_subcommand("run", "Simulate a session in closed loop and print its metrics");
  c_run->add_option("session", run.session, "Session YAML file")->required();
  c_run->add_option("--csv", run.csv, "Write the trace as CSV");
  c_run->add_option("--plot", run.plot, "Render the plots to PNG (offscreen)");
  c_run->add_option("--json", run.json, "Write the metrics as JSON");
  c_run->add_option("--store", run.store, "Record the session revision and run in this SQLite store");
  c_run->add_flag("--quiet", run.quiet, "Do not print the metrics table");

  ExportArgs ex;
  auto* c_ex = app.add_subcommand("export", "Export the tuned controller for a robot");
  c_ex->add_option("session", ex.session, "Session YAML file")->required();
  c_ex->add_option("--format", ex.format, "ros-yaml | c-header | json")->capture_default_str();
  c_ex->add_option("-o,--output", ex.output, "Output file ('-' for stdout)")->capture_default_str();

  RenderArgs rd;
  auto* c_rd = app.add_subcommand("render", "Render the studio window for a session to PNG (offscreen)");
  c_rd->add_option("session", rd.session, "Session YAML file")->required();
  c_rd->add_option("-o,--output", rd.output, "PNG file")->capture_default_str();
  c_rd->add_option("--width", rd.width)->capture_default_str();
  c_rd->add_option("--height", rd.height)->capture_default_str();
  c_rd->add_option("--cursor", rd.cursor, "Time [s] of the horizon overlay (default: mid-run)");

  BenchArgs bn;
  auto* c_bn = app.add_subcommand("bench", "Benchmark closed-loop solve and re-simulation times");
  std::string bench_suite = "all";
  c_bn->add_option("suite", bench_suite,
                   "all (table2 + random + sessions) | table2 (drone, Tumbller QP sequences vs reference solvers) | "
                   "random (random MPC class) | sessions (each shipped session's closed loop) | closed-loop "
                   "(sessions x solvers x horizons) | estimation (paper Table III, Fig. 3)")
      ->check(CLI::IsMember({"all", "table2", "random", "sessions", "closed-loop", "estimation"}))
      ->capture_default_str();
  c_bn->add_option("--session", bn.sessions,
                   "Sessions to benchmark (sessions: default every sessions/*.yaml; closed-loop: Tumbller sine and "
                   "drone step)");
  c_bn->add_option("--solver", bn.solvers, "Solvers to compare (default: all; sessions: each session's own)");
  c_bn->add_option("--horizons", bn.horizons, "Horizons N to run (table2, closed-loop)")->capture_default_str();
  BenchSuiteArgs bs;
  c_bn->add_option("--random-nx", bs.random_nx, "Random class state sizes (nu = nx / 2)")->capture_default_str();
  c_bn->add_option("--random-horizon", bs.random_horizon, "Random class horizon N")->capture_default_str();
  c_bn->add_option("--random-steps", bs.random_steps, "Random class closed-loop steps per problem")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c_bn->add_option("--seed", bs.seed, "Random class seed")->capture_default_str();
  c_bn->add_option("--repeats", bn.repeats, "Timed repetitions (whole runs, or passes over a QP sequence / --qp-dir)")
      ->capture_default_str();
  QpBenchArgs qb;
  c_bn->add_option("--qp-dir", qb.dir, "Replay this QP sequence folder instead of sessions (see qp-dump)");
  c_bn->add_option("--solutions", qb.solutions, "With --qp-dir: write every step's solution to this CSV");
  c_bn->add_option("--eps", qb.eps, "With --qp-dir: solver tolerance (abs = rel; 0 = solver default)");

  QpDumpArgs qd;
  auto* c_qd = app.add_subcommand("qp-dump", "Record the QP of every control step of a session to a folder");
  c_qd->add_option("session", qd.session, "Session YAML file")->required();
  c_qd->add_option("dir", qd.dir, "Output folder (P.mtx, A.mtx, q.mtx, l.mtx, u.mtx, README.txt)")->required();
  c_qd->add_option("--steps", qd.steps, "Control steps to record (0 = the whole run)")->capture_default_str();

  TestsetArgs ts;
  auto* c_ts = app.add_subcommand("testset", "Solve a folder of QPs (e.g. Maros-Meszaros) and report success rates");
  c_ts->add_option("dir", ts.dir, "Folder with one sub-folder per problem")->required();
  c_ts->add_option("--solver", ts.solvers, "Solvers to run")->capture_default_str();
  c_ts->add_option("--time-limit", ts.time_limit, "Time limit per solve [s]")->capture_default_str();
  c_ts->add_option("--eps", ts.eps, "Tolerances (absolute): one solve per problem and tolerance")->capture_default_str();
  c_ts->add_option("--filter", ts.filter, "Only problems whose name matches this regex");
  c_ts->add_option("--max-size", ts.max_size, "Skip problems with n + m above this (0 = no limit)");
  c_ts->add_option("--tolerance", ts.tolerance, "How eps reaches the solver: absolute | osqp-baseline")
      ->check(CLI::IsMember({"absolute", "osqp-baseline"}))
      ->capture_default_str();
  c_ts->add_flag("--verbose", ts.verbose, "One row per problem and tolerance");

  SessionsArgs ss;
  auto* c_ss = app.add_subcommand("sessions", "Inspect the session store: list | show NAME | diff REV REV");
  c_ss->add_option("action", ss.action, "list | show | diff")->check(CLI::IsMember({"list", "show", "diff"}));
  c_ss->add_option("--store", ss.store, "SQLite store")->capture_default_str();
  c_ss->add_option("--name", ss.name, "Session name (show)");
  c_ss->add_option("--a", ss.rev_a, "First revision id (diff)");
  c_ss->add_option("--b", ss.rev_b, "Second revision id (diff)");

  SweepArgs sw;
  auto* c_sw = app.add_subcommand("sweep", "Run a session once per value of one key and tabulate tracking success");
  c_sw->add_option("session", sw.session, "Session YAML file")->required();
  c_sw->add_option("--param", sw.param, "Session key path to sweep: reference.size, controller.horizon, controller.Q[0], "
                                        "controller.R[0], model.parameters.<name>, simulation.duration, ...")
      ->required();
  c_sw->add_option("--from", sw.from, "First value")->required();
  c_sw->add_option("--to", sw.to, "Last value")->required();
  c_sw->add_option("--steps", sw.steps, "Number of evenly spaced values (from and to included)")->capture_default_str();
  c_sw->add_option("--set", sw.set, "KEY=VALUE: override another key first (VALUE is YAML), e.g. simulation.duration=2; "
                                    "repeat for several")
      ->allow_extra_args(false);
  c_sw->add_option("--csv", sw.csv, "Write the table as CSV");
  c_sw->add_option("--state", sw.state, "State judged for tracking (default: the reference's driven state)");
  c_sw->add_option("--tolerance", sw.tolerance,
                   "Final |error| allowed for success, in the state's units (default: 5 % of the reference's range)");
  c_sw->add_option("--bound-tolerance", sw.bound_tolerance,
                   "Bound excursion still counted as respected (default 0: any step past a bound by 1e-6 fails)");
  c_sw->add_option("--scale", sw.scale, "Write scale x value into the session (the table shows value), e.g. 13.1234 "
                                        "for the ballbot step in metres of ball travel (theta = x / 0.0762 m)");

  const auto replay_cmds = add_replay_commands(app);  // replay-log, make-log

  CLI11_PARSE(app, argc, argv);

  mpc::set_log_sink([](mpc::LogLevel level, const std::string& msg) {
    std::cerr << (level == mpc::LogLevel::warning ? "warning: " : level == mpc::LogLevel::error ? "error: " : "")
              << msg << "\n";
  });
  try {
    if (replay_cmds->selected()) return replay_cmds->run();
    if (*c_run) return cmd_run(run);
    if (*c_ex) return cmd_export(ex);
    if (*c_rd) return cmd_render(rd);
    if (*c_bn) {
      if (bench_suite == "estimation") return cmd_bench_estimation();
      if (qb.dir.empty()) {
        if (bench_suite == "closed-loop") return cmd_bench(bn);
        bs.section = bench_suite;
        return cmd_bench_suite(bn, bs);
      }
      qb.repeats = bn.repeats;
      if (!bn.solvers.empty()) qb.solvers = bn.solvers;
      return cmd_qp_bench(qb);
    }
    if (*c_qd) return cmd_qp_dump(qd);
    if (*c_ts) return cmd_testset(ts);
    if (*c_ss) return cmd_sessions(ss);
    if (*c_sw) return cmd_sweep(sw);
  } catch (const mpc::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
