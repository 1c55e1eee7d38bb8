// `bench`: closed-loop solve times and whole-run re-simulation times, as medians and ratios.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "mpc/metrics.hpp"
#include "mpc/scenario.hpp"
#include "mpc/session.hpp"

namespace mpc::cli {
namespace {

constexpr double kFrameBudgetMs = 16.0;  // re-simulation must fit in one GUI frame

std::string default_session() {
  const std::string local = "sessions/tumbller_sine.yaml";
  if (std::filesystem::exists(local)) return local;
  return std::string(MPCSTUDIO_SOURCE_DIR) + "/" + local;
}

}  // namespace

int cmd_bench(const BenchArgs& a) {
  const std::string path = a.session.empty() ? default_session() : a.session;
  const Session base = load_session(path);
  std::printf("bench: %s (%s), %.1f s closed loop, dt %.3g s, solver %s, %d repeats (plus one warm-up)\n",
              base.name.c_str(), path.c_str(), base.simulation.duration, base.controller.dt,
              base.controller.solver.name.c_str(), a.repeats);
  std::printf("%5s %7s %14s %14s %9s %9s %16s %16s %12s\n", "N", "steps", "solve med[us]", "solve p99[us]",
              "iter med", "iter max", "run med [ms]", "rebuild+run[ms]", "/ 16 ms");
  double first_rebuild = 0;
  for (const int N : a.horizons) {
    Session s = base;
    s.controller.horizon = N;
    std::vector<double> solve_us, iters, run_ms, rebuild_ms;
    for (int r = 0; r <= a.repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const Scenario sc = build_scenario(s);
      Simulator sim(sc);
      const auto t1 = std::chrono::steady_clock::now();
      const Trace& tr = sim.run();
      const auto t2 = std::chrono::steady_clock::now();
      if (r == 0) continue;  // warm-up
      for (int k = 0; k < tr.steps(); ++k) {
        solve_us.push_back(tr.solve_us(k));
        iters.push_back(tr.iterations(k));
      }
      run_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      rebuild_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
    }
    const double rebuild = percentile(rebuild_ms, 0.5);
    if (first_rebuild == 0) first_rebuild = rebuild;
    std::printf("%5d %7zu %14.1f %14.1f %9.0f %9.0f %16.2f %16.2f %12.2f\n", N, solve_us.size() / a.repeats,
                percentile(solve_us, 0.5), percentile(solve_us, 0.99), percentile(iters, 0.5),
                percentile(iters, 1.0), percentile(run_ms, 0.5), rebuild, rebuild / kFrameBudgetMs);
  }
  std::printf("'/ 16 ms' is the median rebuild+run time over the one-frame budget for live tuning (< 1 is live).\n");
  return 0;
}

}  // namespace mpc::cli
