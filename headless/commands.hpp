#pragma once
// mpcstudio-headless: each command is a function Args -> engine calls -> output.
#include <string>
#include <vector>

namespace mpc::cli {

struct RunArgs {
  std::string session;
  std::string csv, plot, json, store;
  bool quiet = false;
};
int cmd_run(const RunArgs& a);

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
