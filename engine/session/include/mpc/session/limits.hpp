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
  /// Bytes of a session file: the YAML tree takes tens of times its text, so a typo'd 100 MB
  /// file would take gigabytes; large matrices belong in .mtx, .csv or .mat files beside it.
  std::size_t max_session_bytes = 4u << 20;
  /// Values (list entries) of a session file, counted before it is parsed: the YAML tree takes
  /// ~0.5 KB per value, so 100000 values are 50 MB and a 300 x 300 inline matrix still fits.
  long long max_session_values = 100000;
  /// Largest weight (Q, QN, R entry): the solvers take coefficients below 1e20 only (1e20 and
  /// beyond is infinite), and the condensed Hessian sums weights times the model's gains.
  double max_weight = 1e16;
  /// Largest magnitude of an initial state, a reference parameter or a disturbance offset: no
  /// working loop reaches it, and its square overflows the cost (bounds past 1e20 are infinite).
  double max_value = 1e15;
  /// Largest ratio between two weights, or two finite bounds, before a warning: double precision
  /// resolves about 1e-16, and the solvers' tolerances need a few digits of that.
  double max_ratio = 1e12;
};

/// The limits sessions are checked against (README "Limits").
const RunLimits& run_limits();

}  // namespace mpc
