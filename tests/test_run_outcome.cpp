// A run that failed says so: the failed solves and the first state to diverge are listed in
// the metrics (and the command line exits 3 on them). A run stopped early keeps the steps done,
// equal to the same steps of a whole run.
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "mpc/common/io.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/metrics.hpp"
#include "mpc/sim/simulator.hpp"
#include "test_helpers.hpp"

using namespace mpc;

namespace {

Scenario scenario_of(const std::string& rel_path) {
  return build_scenario(parse_session(read_file(test::source_path(rel_path)), rel_path));
}

}  // namespace

TEST_CASE("a diverging run lists its failed solves and the state that diverged", "[metrics][outcome]") {
  const Scenario sc = scenario_of("tests/data/diverging_qn_q.yaml");
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const Metrics m = compute_metrics(tr, sc.problem);
  REQUIRE(m.failed());
  REQUIRE(m.failures.size() == 2);
  CHECK(m.failures[0] == std::to_string(m.failed_solves) + " of 1000 solves failed (" + std::to_string(m.fallbacks) +
                             " steps used the fallback input)");
  CHECK(m.failed_solves > 500);
  // The divergence sentence names the first step at which some state passed 1e6 times its
  // scale; find that step independently from the trace.
  // Scales max(1, |x0|, |reference|, finite bounds): x (reference 0.3) and theta_dot 1, x_dot
  // (bounds ±1) 1, theta (bounds ±pi/2) pi/2.
  const double scale[4] = {1.0, 1.0, 1.5707963267948966, 1.0};
  int first = -1;
  for (int k = 0; k < tr.steps() && first < 0; ++k)
    for (int i = 0; i < tr.nx; ++i)
      if (!std::isfinite(tr.x(i, k)) || std::abs(tr.x(i, k)) > 1e6 * scale[i]) first = k;
  REQUIRE(first >= 0);
  CHECK(m.failures[1].starts_with("the state diverged: "));
  char at[64];
  std::snprintf(at, sizeof at, " at t = %.4g s", tr.t(first));
  CHECK(m.failures[1].find(at) != std::string::npos);
}

TEST_CASE("the shipped sessions run without failures", "[metrics][outcome]") {
  for (const char* path : {"sessions/tumbller_sine.yaml", "sessions/drone_step.yaml", "sessions/diffdrive_goal.yaml"}) {
    const Scenario sc = scenario_of(path);
    Simulator sim(sc);
    const Metrics m = compute_metrics(sim.run(), sc.problem);
    INFO(path);
    CHECK(m.failures.empty());
  }
}

TEST_CASE("a run stopped early keeps exactly the steps done", "[simulator][outcome]") {
  const Scenario sc = scenario_of("sessions/tumbller_sine.yaml");
  Simulator whole(sc);
  const Trace full = whole.run();

  Simulator sim(sc);
  std::atomic<bool> stop{false};
  RunControl rc;
  rc.stop = &stop;
  rc.progress_every = 10;
  int reports = 0;
  rc.progress = [&](int done, int total) {
    ++reports;
    CHECK(total == 1000);
    if (done == 250) stop = true;  // as Ctrl+C would, between two steps
  };
  const Trace& cut = sim.run(rc);
  CHECK(reports == 25);
  REQUIRE(cut.steps() == 250);
  CHECK(sim.planned_steps() == 1000);
  CHECK(cut.x == full.x.leftCols(250));
  CHECK(cut.u == full.u.leftCols(250));
  CHECK(cut.pred_x == full.pred_x.leftCols(250));
  CHECK(std::vector<SolveStatus>(full.status.begin(), full.status.begin() + 250) == cut.status);
  // The next run simulates the whole duration again.
  stop = false;
  CHECK(sim.run().steps() == 1000);
}
