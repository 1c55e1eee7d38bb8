#pragma once
// The per-iteration record of chosen steps of a QP sequence, replayed as the closed loop solved
// them (`mpcstudio-headless bench --trace-iterations`, the GUI's iterations of the step at the
// cursor).
#include <string>
#include <vector>

#include "mpc/io/qp_io.hpp"
#include "mpc/session/session.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

/// One traced step of a sequence.
struct TracedStep {
  int step = 0;
  SolveStatus status = SolveStatus::unsolved;
  int iterations = 0;
  double objective = 0.0;                ///< ½ xᵀPx + q_kᵀx of the returned x
  SolverInfo info;                       ///< the solver's info after the step
  std::vector<IterationRecord> records;  ///< one per iteration (QpSolver::iteration_log)
  int dropped = 0;                       ///< records beyond the log's room
};

/// Replays `seq` through the solver of `config` as bench_qp_sequence does (setup, then per step
/// update_q, update_bounds and a warm-started solve) up to step first + count − 1, recording the
/// iterations of steps first .. first + count − 1. setup() gets `setup_qp` (default: the first
/// QP of the sequence). `problem` is the MPC problem the sequence was posed on (needed by the
/// structured solvers; may be null for the others). Throws InputError for a step range outside
/// the sequence or a setup that fails.
std::vector<TracedStep> trace_iterations(const QpSequence& seq, const SolverConfig& config, const MpcProblem* problem,
                                         int first, int count, const Qp* setup_qp = nullptr);

/// The same for a session's closed loop (record_qp_sequence), solved as the loop solved it: set
/// up on the controller's QP of the session's problem, then warm-started step by step. The
/// solver is the session's with its settings, or the one named `solver` (its settings from the
/// session where it is the session's solver, else defaults). A session whose controller is
/// decoupled traces its whole problem as one QP.
std::vector<TracedStep> trace_session_iterations(const Session& session, const std::string& solver, int first,
                                                 int count);

/// One line: the step, status, iterations, objective and the solver's info fields.
std::string format_step_summary(const TracedStep& s);
/// A step's records as text cells: the header (it, then the columns the solver fills among prim
/// res, dual res, gap, mu, rho, step, dual step, active, event) and one row per iteration ("-"
/// where a record has no value).
struct IterationTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
IterationTable iteration_table(const TracedStep& s);
/// That table as text, right-aligned columns, one line per row ("(no iterations)" for none).
std::string format_iteration_table(const TracedStep& s);

}  // namespace mpc
