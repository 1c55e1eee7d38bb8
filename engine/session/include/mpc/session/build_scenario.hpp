#pragma once
// A session resolved against the shipped models: the scenario a run, an export or a replay
// starts from, and a whole run in one call.
#include "mpc/session/session.hpp"
#include "mpc/sim/metrics.hpp"
#include "mpc/sim/scenario.hpp"
#include "mpc/sim/simulator.hpp"
#include "mpc/sim/trace.hpp"

namespace mpc {

/// Throws InputError naming the key path.
Scenario build_scenario(const Session& session);

/// build_scenario + Simulator::run + compute_metrics in one call.
struct RunResult {
  Trace trace;
  Metrics metrics;
  bool stopped = false;  ///< control.stop ended the run early (the trace holds the steps done)
};
RunResult run_session(const Session& session, const RunControl& control = {});

}  // namespace mpc
