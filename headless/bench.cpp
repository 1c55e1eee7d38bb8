// `bench`: closed-loop solve times and whole-run re-simulation times, as medians and ratios.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "mpc/estimation_bench.hpp"
#include "mpc/log.hpp"
#include "mpc/metrics.hpp"
#include "mpc/scenario.hpp"
#include "mpc/session.hpp"
#include "mpc/solver_factory.hpp"

namespace mpc::cli {
namespace {

constexpr double kFrameBudgetMs = 16.0;  // re-simulation must fit in one GUI frame

std::string shipped(const std::string& rel) {
  if (std::filesystem::exists(rel)) return rel;
  return std::string(MPCSTUDIO_SOURCE_DIR) + "/" + rel;
}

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
  std::printf("bench: closed-loop replays, %d timed repeats each (plus one warm-up); times are update+solve per "
              "step and whole re-simulation\n",
              a.repeats);
  for (const auto& path : paths) {
    const Session base = load_session(path);
    std::vector<std::string> solvers = a.solvers;
    if (solvers.empty()) solvers = solver_names();
    std::printf("\n%s (%s): %.1f s at dt %.3g s, %s plant\n", base.name.c_str(), path.c_str(),
                base.simulation.duration, base.controller.dt, base.simulation.plant.c_str());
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
  std::printf("\n'/ 16 ms': median rebuild+run over the one-frame budget for live tuning (< 1 is live). "
              "'/ first': median solve time over the first solver's at the same N.\n");
  return 0;
}

int cmd_bench_estimation() {
  std::printf("%s\n%s", format_tilt_bench(run_tilt_bench()).c_str(), format_table3(run_table3()).c_str());
  return 0;
}

}  // namespace mpc::cli
