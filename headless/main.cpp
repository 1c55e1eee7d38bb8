// mpcstudio-headless: replay sessions, benchmark, export and render without a display.
#include <CLI/CLI.hpp>
#include <chrono>
#include <exception>
#include <functional>
#include <iostream>
#include <memory>
#include <vector>

#include "bench.hpp"
#include "commands.hpp"
#include "exit_codes.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/log.hpp"
#include "mpc/common/text.hpp"
#include "mpc/common/version.hpp"
#include "mpc/linalg/kernels.hpp"
#include "mpc/session/session_template.hpp"
#include "mpc/session/store.hpp"
#include "qp_commands.hpp"
#include "replay_commands.hpp"
#include "sweep.hpp"

namespace {

using namespace mpc::cli;

/// A subcommand registered on the app and what runs it with its parsed arguments.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

void add_run(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<RunArgs>();
  auto* c = app.add_subcommand("run", "Simulate a session in closed loop and print its metrics");
  c->add_option("session", a->session, "Session YAML file")->required();
  c->add_option("--csv", a->csv, "Write the trace as CSV ('-' for stdout)");
  c->add_option("--plot", a->plot, "Render the plots to PNG (offscreen)");
  c->add_option("--json", a->json, "Write the metrics (and step 0's plan) as JSON ('-' for stdout)");
  c->add_option("--plans", a->plans,
                "Write the predicted state and input trajectories as CSV: one row per control step and stage ('-' for "
                "stdout)");
  c->add_option("--plan-steps", a->plan_steps, "With --plans: only these control steps, e.g. 0,50,100");
  c->add_option("--store", a->store, "Record the session revision and run in this SQLite store");
  a->store_wait = std::chrono::duration<double>(mpc::kStoreBusyWait).count();
  c->add_option("--store-wait", a->store_wait,
                "Seconds to wait for a store another process holds; past it the run is kept beside the store "
                "and the exit code is 4")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  c->add_flag("--quiet", a->quiet, "Do not print the metrics table");
  c->add_flag("--progress", a->progress,
              "Print progress lines on stderr even when it is not a terminal (on a terminal a progress line is "
              "redrawn once a run takes over a second); Ctrl+C stops a run and writes the steps done");
  commands.push_back({c, [a] { return cmd_run(*a); }});
}

void add_check(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<CheckArgs>();
  auto* c =
      app.add_subcommand("check",
                         "Check a session's model and tuning: modes, controllability, observability, sample time, "
                         "unconstrained closed loop, reachable references");
  c->add_option("session", a->session, "Session YAML file")->required();
  c->add_option("--json", a->json, "Write the report as JSON");
  commands.push_back({c, [a] { return cmd_check(*a); }});
}

void add_new(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<NewArgs>();
  auto* c = app.add_subcommand("new", "Write a commented, runnable template session for a robot of your own");
  c->add_flag("--linear", a->linear, "A linear model: chains of integrators (matrices A, B)");
  c->add_flag("--nonlinear", a->nonlinear, "A nonlinear model: damped pendulums (equations with parameters)");
  c->add_option("--states", a->states, "Number of states")
      ->check(CLI::Range(1, mpc::kTemplateMaxSize))
      ->capture_default_str();
  c->add_option("--inputs", a->inputs, "Number of inputs")
      ->check(CLI::Range(1, mpc::kTemplateMaxSize))
      ->capture_default_str();
  c->add_option("-o,--output", a->output, "Session file to write ('-' for stdout)")->required();
  c->add_flag("--force", a->force, "Overwrite the file if it exists");
  commands.push_back({c, [a] { return cmd_new(*a); }});
}

void add_export(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<ExportArgs>();
  auto* c = app.add_subcommand("export", "Export the tuned controller for a robot");
  c->add_option("session", a->session, "Session YAML file")->required();
  c->add_option("--format", a->format, "ros-yaml | c-header | json")->capture_default_str();
  c->add_option("-o,--output", a->output, "Output file ('-' for stdout)")->capture_default_str();
  commands.push_back({c, [a] { return cmd_export(*a); }});
}

void add_render(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<RenderArgs>();
  auto* c = app.add_subcommand("render", "Render the studio window for a session to PNG (offscreen)");
  c->add_option("session", a->session, "Session YAML file")->required();
  c->add_option("-o,--output", a->output, "PNG file")->capture_default_str();
  c->add_option("--width", a->width)->capture_default_str();
  c->add_option("--height", a->height)->capture_default_str();
  c->add_option("--cursor", a->cursor, "Time [s] of the horizon overlay (default: mid-run)");
  commands.push_back({c, [a] { return cmd_render(*a); }});
}

/// `bench`: a suite of sessions and solvers, or (--qp-dir) a recorded QP sequence.
struct BenchCommandArgs {
  std::string suite = "all";
  BenchArgs bench;
  BenchSuiteArgs suite_args;
  QpBenchArgs qp;
  BenchTraceArgs trace;
};

int run_bench(BenchCommandArgs& a) {
  if (a.trace.on) return cmd_bench_trace(a.bench, a.trace);
  if (a.suite == "estimation") return cmd_bench_estimation();
  if (a.suite == "plants") return cmd_bench_plants(a.bench);
  if (a.qp.dir.empty()) {
    if (a.suite == "closed-loop") return cmd_bench(a.bench);
    a.suite_args.section = a.suite;
    return cmd_bench_suite(a.bench, a.suite_args);
  }
  a.qp.repeats = a.bench.repeats;
  if (!a.bench.solvers.empty()) a.qp.solvers = a.bench.solvers;
  return cmd_qp_bench(a.qp);
}

void add_bench(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<BenchCommandArgs>();
  auto* c = app.add_subcommand("bench", "Benchmark closed-loop solve and re-simulation times");
  c->add_option("suite", a->suite,
                "all (table2 + random + sessions) | table2 (drone, Tumbller QP sequences vs reference solvers) | "
                "random (random MPC class) | sessions (each shipped session's closed loop) | closed-loop "
                "(sessions x solvers x horizons) | estimation (paper Table III, Fig. 3) | plants (compiled robots vs "
                "the same written as equations)")
      ->check(CLI::IsMember({"all", "table2", "random", "sessions", "closed-loop", "estimation", "plants"}))
      ->capture_default_str();
  c->add_option("--session", a->bench.sessions,
                "Sessions to benchmark (sessions: default every sessions/*.yaml; closed-loop: Tumbller sine and "
                "drone step)");
  c->add_option("--solver", a->bench.solvers, "Solvers to compare (default: all; sessions: each session's own)");
  c->add_option("--horizons", a->bench.horizons, "Horizons N to run (table2, closed-loop)")->capture_default_str();
  c->add_option("--random-nx", a->suite_args.random_nx, "Random class state sizes (nu = nx / 2)")
      ->capture_default_str();
  c->add_option("--random-horizon", a->suite_args.random_horizon, "Random class horizon N")->capture_default_str();
  c->add_option("--random-steps", a->suite_args.random_steps, "Random class closed-loop steps per problem")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_option("--seed", a->suite_args.seed, "Random class seed")->capture_default_str();
  c->add_option("--repeats", a->bench.repeats,
                "Timed repetitions (whole runs, or passes over a QP sequence / --qp-dir)")
      ->capture_default_str();
  c->add_option("--qp-dir", a->qp.dir, "Replay this QP sequence folder instead of sessions (see qp-dump)");
  c->add_option("--solutions", a->qp.solutions, "With --qp-dir: write every step's solution to this CSV");
  c->add_option("--eps", a->qp.eps, "With --qp-dir: solver tolerance (abs = rel; 0 = solver default)");
  c->add_flag("--trace-iterations", a->trace.on,
              "Print the per-iteration record (residuals, step length, mu or rho) of --trace-step for each "
              "--session (default: Tumbller sine) and --solver (default: the session's own)");
  c->add_option("--trace-step", a->trace.step, "With --trace-iterations: the first control step traced")
      ->capture_default_str();
  c->add_option("--trace-steps", a->trace.steps, "With --trace-iterations: how many steps")->capture_default_str();
  commands.push_back({c, [a] { return run_bench(*a); }});
}

void add_qp_dump(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<QpDumpArgs>();
  auto* c = app.add_subcommand("qp-dump", "Record the QP of every control step of a session to a folder");
  c->add_option("session", a->session, "Session YAML file")->required();
  c->add_option("dir", a->dir, "Output folder (P.mtx, A.mtx, q.mtx, l.mtx, u.mtx, README.txt)")->required();
  c->add_option("--steps", a->steps, "Control steps to record (0 = the whole run)")->capture_default_str();
  commands.push_back({c, [a] { return cmd_qp_dump(*a); }});
}

void add_testset(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<TestsetArgs>();
  auto* c = app.add_subcommand("testset", "Solve a folder of QPs (e.g. Maros-Meszaros) and report success rates");
  c->add_option("dir", a->dir, "Folder with one sub-folder per problem")->required();
  c->add_option("--solver", a->solvers, "Solvers to run")->capture_default_str();
  c->add_option("--time-limit", a->time_limit, "Time limit per solve [s]")->capture_default_str();
  c->add_option("--eps", a->eps, "Tolerances (absolute): one solve per problem and tolerance")->capture_default_str();
  c->add_option("--filter", a->filter, "Only problems whose name matches this regex");
  c->add_option("--max-size", a->max_size, "Skip problems with n + m above this (0 = no limit)");
  c->add_option("--tolerance", a->tolerance, "How eps reaches the solver: absolute | osqp-baseline")
      ->check(CLI::IsMember({"absolute", "osqp-baseline"}))
      ->capture_default_str();
  c->add_flag("--verbose", a->verbose, "One row per problem and tolerance");
  commands.push_back({c, [a] { return cmd_testset(*a); }});
}

void add_sessions(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<SessionsArgs>();
  auto* c = app.add_subcommand("sessions", "Inspect the session store: list | show NAME | diff REV REV");
  c->add_option("action", a->action, "list | show | diff")->check(CLI::IsMember({"list", "show", "diff"}));
  c->add_option("--store", a->store, "SQLite store")->capture_default_str();
  c->add_option("--name", a->name, "Session name (show)");
  c->add_option("--a", a->rev_a, "First revision id (diff)");
  c->add_option("--b", a->rev_b, "Second revision id (diff)");
  commands.push_back({c, [a] { return cmd_sessions(*a); }});
}

void add_sweep(CLI::App& app, std::vector<Command>& commands) {
  auto a = std::make_shared<SweepArgs>();
  auto* c = app.add_subcommand("sweep", "Run a session once per value of one key and tabulate tracking success");
  c->add_option("session", a->session, "Session YAML file")->required();
  c->add_option("--param", a->param,
                "Session key path to sweep: reference.size, controller.horizon, controller.Q[0], "
                "controller.R[0], model.parameters.<name>, simulation.duration, ...")
      ->required();
  c->add_option("--from", a->from, "First value")->required();
  c->add_option("--to", a->to, "Last value")->required();
  c->add_option("--steps", a->steps, "Number of evenly spaced values (from and to included)")->capture_default_str();
  c->add_option("--set", a->set,
                "KEY=VALUE: override another key first (VALUE is YAML), e.g. simulation.duration=2; "
                "repeat for several")
      ->allow_extra_args(false);
  c->add_option("--csv", a->csv, "Write the table as CSV");
  c->add_option("--state", a->state, "State judged for tracking (default: the reference's driven state)");
  c->add_option("--tolerance", a->tolerance,
                "Final |error| allowed for success, in the state's units (default: 5 % of the reference's range)");
  c->add_option("--bound-tolerance", a->bound_tolerance,
                "Bound excursion still counted as respected (default 0: any step past a bound by 1e-6 fails)");
  c->add_option("--scale", a->scale,
                "Write scale x value into the session (the table shows value), e.g. 13.1234 "
                "for the ballbot step in metres of ball travel (theta = x / 0.0762 m)");
  commands.push_back({c, [a] { return cmd_sweep(*a); }});
}

/// Runs the subcommand given on the command line and maps what it throws to an exit code.
int run_selected(const std::vector<Command>& commands, const ReplayCommands& replay) {
  mpc::set_log_sink([](mpc::LogLevel level, const std::string& msg) {
    std::cerr << (level == mpc::LogLevel::warning ? "warning: "
                  : level == mpc::LogLevel::error ? "error: "
                                                  : "")
              << mpc::terminal_safe(msg) << "\n";
  });
  try {
    if (replay.selected()) return replay.run();
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const mpc::InputError& e) {
    std::cerr << "error: " << mpc::terminal_safe(e.what()) << "\n";
    return kExitBadInput;
  } catch (const mpc::BusyError& e) {
    std::cerr << "error: " << mpc::terminal_safe(e.what()) << "\n";
    return kExitBusy;
  } catch (const std::exception& e) {
    std::cerr << "error: " << mpc::terminal_safe(e.what()) << "\n";
    return kExitInternal;
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"MPC Studio headless: run sessions, benchmark solvers, export controllers, render plots"};
  app.set_version_flag("--version", [] {
    return std::string("mpcstudio-headless ") + mpc::kVersion + " (dense kernels " + mpc::dense_kernels_name() + ")";
  });
  app.require_subcommand(1);
  std::vector<Command> commands;
  add_run(app, commands);
  add_check(app, commands);
  add_new(app, commands);
  add_export(app, commands);
  add_render(app, commands);
  add_bench(app, commands);
  add_qp_dump(app, commands);
  add_testset(app, commands);
  add_sessions(app, commands);
  add_sweep(app, commands);
  const auto replay = add_replay_commands(app);  // replay-log, make-log

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the help, the version or the error
    return code == 0 ? mpc::cli::kExitOk : mpc::cli::kExitBadInput;
  }
  return run_selected(commands, *replay);
}
