#pragma once
// The sizes a session may ask for, checked when it is read, before any work or allocation:
// past them a typo (horizon: 100000, dt: 1e-12, duration: 1e12) would take minutes and
// gigabytes before failing. Each refusal says the size, the limit and the key to change.
#include <cstddef>

namespace mpc {

struct RunLimits {
  /// QP variables nx (N + 1) + nu N of one control step.
  long long max_qp_variables = 200000;
  /// Control steps of one run (simulation.duration / controller.dt).
  long long max_steps = 10000000;
  /// Bytes of the run's trace (states, inputs, references and the predicted horizons of every step).
  double max_trace_bytes = 4.0 * 1024 * 1024 * 1024;
  /// RK4 steps per control period (simulation.substeps).
  int max_substeps = 10000;
};

/// The limits sessions are checked against (README "Limits").
const RunLimits& run_limits();

}  // namespace mpc
