#pragma once
// mpcstudio-headless replay-log (a recorded log through a session's estimator and MPC) and
// make-log (a log from a simulated robot with realistic sensors).
#include <memory>
#include <string>

namespace CLI {
class App;
}

namespace mpc::cli {

struct ReplayLogArgs {
  std::string log, session, plot, csv;
};
/// Prints the replay report (dropped samples, missing values, truncated last line, per-input
/// command differences); writes the estimate CSV and the plot if asked. Returns 0.
int cmd_replay_log(const ReplayLogArgs& a);

struct MakeLogArgs {
  std::string session, output;
  unsigned seed = 1;
  double duration = 0.0;     ///< [s], 0 = the session's simulation.duration
  double spike_rate = -1.0;  ///< [1/s], < 0 = the generator's default
};
int cmd_make_log(const MakeLogArgs& a);

/// The two subcommands registered on the app, with their parsed arguments.
struct ReplayCommands {
  CLI::App* replay = nullptr;
  CLI::App* make = nullptr;
  ReplayLogArgs replay_args;
  MakeLogArgs make_args;
  /// True if one of them was given on the command line.
  bool selected() const;
  /// Runs the one given (call inside main's error handling).
  int run() const;
};
std::unique_ptr<ReplayCommands> add_replay_commands(CLI::App& app);

}  // namespace mpc::cli
