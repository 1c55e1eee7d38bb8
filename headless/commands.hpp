#pragma once
// mpcstudio-headless: each command is a function Args -> engine calls -> output.
#include <string>
#include <vector>

namespace mpc::cli {

struct RunArgs {
  std::string session;
  std::string csv, plot, json, store;
  std::string plans;       ///< CSV of the predicted trajectories ("" = none)
  std::string plan_steps;  ///< "0,50,100": the steps --plans writes ("" = every step)
  double store_wait = 30;  ///< seconds a store another process holds is waited for (kStoreBusyWait)
  bool quiet = false;
  bool progress = false;  ///< progress lines on stderr even when it is not a terminal
};
/// Simulates, writes what was asked and stores the revision and its run together. A store that
/// stays busy past --store-wait is a BusyError (exit 4) after the run was kept beside the store.
int cmd_run(const RunArgs& a);

struct CheckArgs {
  std::string session, json;
};
/// The model report (mpc/sim/model_check.hpp): modes, ranks, sampling, closed loop, steady states.
int cmd_check(const CheckArgs& a);

struct NewArgs {
  bool linear = false, nonlinear = false;
  int states = 2, inputs = 1;
  std::string output;
  bool force = false;
};
/// A commented template session for a robot of one's own (mpc/session/session_template.hpp).
int cmd_new(const NewArgs& a);

struct ExportArgs {
  std::string session, format = "json", output = "-";
};
int cmd_export(const ExportArgs& a);

struct RenderArgs {
  std::string session, output = "studio.png";
  int width = 1600, height = 1000;
  double cursor = -1;
};
int cmd_render(const RenderArgs& a);

struct BenchArgs {
  std::vector<std::string> sessions;  ///< default: the Tumbller sine and drone step sessions
  std::vector<std::string> solvers;   ///< default: each session's own solver
  std::vector<int> horizons{10, 20, 40};
  int repeats = 7;
};
int cmd_bench(const BenchArgs& a);
/// The paper's estimation comparisons: Table III (MHE vs kinematic KF) and Fig. 3 (tilt KF vs
/// complementary filter).
int cmd_bench_estimation();

struct SessionsArgs {
  std::string action = "list";  ///< list | show | diff
  std::string store = "studio.db";
  std::string name;
  long long rev_a = 0, rev_b = 0;
};
int cmd_sessions(const SessionsArgs& a);

}  // namespace mpc::cli
