// Recording the QPs of a session's closed-loop run as a QP sequence.
#include "mpc/io/qp_record.hpp"

#include <algorithm>
#include <cstdio>

#include "mpc/common/error.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/sim/reference.hpp"

namespace mpc {

QpSequence record_qp_sequence(const Session& session, int max_steps, int qp_horizon) {
  const Scenario scenario = build_scenario(session);
  Simulator sim(scenario);
  const Trace& trace = sim.run();
  const int steps = max_steps > 0 ? std::min(max_steps, trace.steps()) : trace.steps();
  if (steps < 1) throw InputError("simulation.duration", "the run has no control step to record");

  // The controller's QP: copying its builder keeps P and A exactly; replaying each step's x̂ and
  // reference window through update() reproduces the q, l, u that step solved. At another
  // horizon, the same problem with N = qp_horizon.
  MpcProblem posed = scenario.problem;
  if (qp_horizon > 0) posed.horizon = qp_horizon;
  QpBuilder builder =
      qp_horizon > 0 && qp_horizon != scenario.problem.horizon ? QpBuilder(posed) : sim.controller().builder();
  const SparseLayout& L = builder.layout();
  const MpcProblem& p = posed;
  const auto reference = make_scenario_reference(scenario);  // u_ref with the operating input, as solved
  Eigen::MatrixXd x_ref(L.nx, L.N + 1), u_ref(L.nu, L.N);

  QpSequence seq;
  seq.name = session.name.empty() ? session.model : session.name;
  seq.q.resize(L.n(), steps);
  seq.l.resize(L.m(), steps);
  seq.u.resize(L.m(), steps);
  const Eigen::MatrixXd& hold = p.model.hold_offset;  // first-order hold: the QP starts from x̂ − Γ2 u
  Eigen::VectorXd start(L.nx);
  for (int k = 0; k < steps; ++k) {
    sample_window(*reference, trace.t(k), p.model.dt, x_ref, u_ref);
    start = trace.x_hat.col(k);
    if (hold.size() > 0) start -= hold * (k > 0 ? Eigen::VectorXd(trace.u.col(k - 1)) : Eigen::VectorXd(u_ref.col(0)));
    builder.update(start, x_ref, u_ref);
    seq.q.col(k) = builder.q();
    seq.l.col(k) = builder.l();
    seq.u.col(k) = builder.u();
  }
  seq.first = builder.qp();
  seq.first.q = seq.q.col(0);
  seq.first.l = seq.l.col(0);
  seq.first.u = seq.u.col(0);

  char head[512];
  std::snprintf(head, sizeof head,
                "QP sequence recorded from session '%s' (model %s): %d control steps of %.6g s, %s plant, "
                "solver %s, closed loop at N = %d, QPs posed at N = %d.\n\n",
                session.name.c_str(), session.model.c_str(), steps, p.model.dt, session.simulation.plant.c_str(),
                session.controller.solver.name.c_str(), scenario.problem.horizon, p.horizon);
  seq.readme = head + describe_mpc_layout(L, scenario.robot->state_names, scenario.robot->input_names);
  return seq;
}

}  // namespace mpc
