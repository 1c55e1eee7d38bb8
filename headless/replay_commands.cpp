#include "replay_commands.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/io/log_replay.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "offscreen.hpp"

namespace mpc::cli {

namespace {

std::string unit(const std::vector<std::string>& units, std::size_t j) {
  return j < units.size() && !units[j].empty() ? " " + units[j] : "";
}

std::string list(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& e : v) s += (s.empty() ? "" : ", ") + e;
  return s;
}

}  // namespace

int cmd_replay_log(const ReplayLogArgs& a) {
  const Session session = load_session(a.session);
  const Scenario scenario = build_scenario(session);
  const Log log = read_log_csv(a.log);
  const LogReplayReport r = replay_log(log, scenario);

  std::vector<std::string> measured;
  for (std::size_t i = 0; i < session.estimator.measured.size(); ++i) measured.push_back(session.estimator.measured[i]);
  if (measured.empty()) measured = r.state_names;
  std::cout << "replay " << a.log << " with " << session.name << " (" << a.session << "): " << r.samples
            << " samples, dt " << r.dt << " s (log spacing " << r.dt_min << " .. " << r.dt_max << " s), estimator "
            << r.estimator << "\n";
  std::cout << "measurements " << list(r.measurement_columns) << " -> " << list(measured);
  if (!r.input_columns.empty()) std::cout << "; inputs " << list(r.input_columns) << " -> " << list(r.input_names);
  std::cout << "\n";
  std::cout << "dropped samples " << r.dropped << " (missing " << r.dropped_missing << ", gated "
            << r.dropped - r.dropped_missing << ") | missing values " << r.missing_values << " | held inputs "
            << r.held_inputs << " | truncated last line: " << (r.truncated_last_line ? "yes" : "no") << "\n";
  const auto& units = scenario.robot->input_units;
  for (std::size_t j = 0; j < r.inputs.size(); ++j) {
    const InputComparison& c = r.inputs[j];
    std::cout << "input " << c.name << " (column " << c.column << "): new tuning vs logged: rms diff " << c.rms
              << unit(units, j) << ", max diff " << c.max_abs << unit(units, j) << " at t = " << c.max_time
              << " s, over " << c.samples << " samples\n";
  }
  if (!r.inputs.empty()) std::cout << "mpc fallbacks " << r.mpc_fallbacks << "\n";
  if (r.samples > 0) {
    std::cout << "final estimate:";
    for (std::size_t i = 0; i < r.state_names.size(); ++i)
      std::cout << " " << r.state_names[i] << " = " << r.x_hat(static_cast<Eigen::Index>(i), r.samples - 1);
    std::cout << "\n";
  }
  if (!a.csv.empty()) {
    std::ostringstream o;
    write_replay_csv(r, o);
    write_file_atomic(a.csv, o.str());
    std::cout << "estimate: " << a.csv << "\n";
  }
  if (!a.plot.empty()) {
    const Trace tr = replay_trace(r);
    MpcProblem pb = scenario.problem;  // bounds for the doubled input rows (logged, new)
    if (tr.nu == 2 * pb.nu()) {
      Eigen::VectorXd lo(tr.nu), hi(tr.nu);
      lo << pb.u_min, pb.u_min;
      hi << pb.u_max, pb.u_max;
      pb.u_min = lo;
      pb.u_max = hi;
    }
    gui::render_plots_png(tr, pb, a.plot);
    std::cout << "plot: " << a.plot << "\n";
  }
  return 0;
}

int cmd_make_log(const MakeLogArgs& a) {
  const Session session = load_session(a.session);
  const Scenario scenario = build_scenario(session);
  LogGenerationSettings g;
  g.seed = a.seed;
  g.duration = a.duration;
  if (a.spike_rate >= 0) g.spike_rate = a.spike_rate;
  const GeneratedLog out = generate_log(scenario, g);
  write_file_atomic(a.output, out.csv);
  std::cout << "log " << a.output << ": " << out.samples << " samples, seed " << a.seed << ", columns "
            << list(out.columns) << "\n";
  std::cout << "corrupted samples " << out.spike_samples.size();
  if (!out.spike_samples.empty()) {
    std::cout << " at";
    for (int k : out.spike_samples) std::cout << " " << k;
  }
  std::cout << "\nrobot's own estimate rmse " << out.estimator_rmse << "\n";
  return 0;
}

bool ReplayCommands::selected() const { return (replay && replay->parsed()) || (make && make->parsed()); }

int ReplayCommands::run() const {
  if (replay && replay->parsed()) return cmd_replay_log(replay_args);
  return cmd_make_log(make_args);
}

std::unique_ptr<ReplayCommands> add_replay_commands(CLI::App& app) {
  auto c = std::make_unique<ReplayCommands>();
  c->replay = app.add_subcommand("replay-log", "Replay a recorded CSV log through a session's estimator and MPC");
  c->replay->add_option("log", c->replay_args.log, "CSV log (header row, time first)")->required();
  c->replay->add_option("--session", c->replay_args.session, "Session YAML whose estimator.log maps the columns")
      ->required();
  c->replay->add_option("--plot", c->replay_args.plot, "Render estimate and commands (logged vs new) to PNG");
  c->replay->add_option("--csv", c->replay_args.csv, "Write the estimate and the commands as CSV");

  c->make = app.add_subcommand("make-log", "Write a CSV log from a simulated robot (sensors, noise, corruption)");
  c->make->add_option("session", c->make_args.session, "Session YAML (its estimator names the measured states)")
      ->required();
  c->make->add_option("output", c->make_args.output, "CSV file to write")->required();
  c->make->add_option("--seed", c->make_args.seed, "Random seed")->capture_default_str();
  c->make->add_option("--duration", c->make_args.duration, "[s], 0 = the session's simulation.duration")
      ->capture_default_str();
  c->make->add_option("--spike-rate", c->make_args.spike_rate, "I2C corruptions per second (default 1.5)");
  return c;
}

}  // namespace mpc::cli
