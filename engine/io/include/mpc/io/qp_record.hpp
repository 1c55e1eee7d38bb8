#pragma once
// The QPs a session's closed loop solves, recorded as a QP sequence (qp-dump, bench).
#include "mpc/io/qp_io.hpp"
#include "mpc/session/session.hpp"

namespace mpc {

/// The QPs of a session's closed-loop run: builds the scenario, simulates it exactly as
/// Simulator::run does (the session's controller and solver) and records, for each of the
/// first min(max_steps, run steps) control steps, the q, l, u the controller's QpBuilder wrote
/// for that step's x̂ and reference window. P and A are the controller's. max_steps ≤ 0 records
/// every step. readme describes the variable and row order (SparseLayout) with the names.
///
/// With qp_horizon > 0 the states and reference windows still come from the session's own closed
/// loop, but each QP is posed at horizon qp_horizon (P and A of that horizon): the same visited
/// states for every horizon, also for a horizon whose own closed loop would not be stable.
QpSequence record_qp_sequence(const Session& session, int max_steps, int qp_horizon = 0);

}  // namespace mpc
