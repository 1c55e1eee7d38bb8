// Per-iteration records of chosen steps of a QP sequence or a session's closed loop, and their tables.
#include "mpc/bench/iteration_trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mpc/common/error.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/session/build_scenario.hpp"

namespace mpc {

std::vector<TracedStep> trace_iterations(const QpSequence& seq, const SolverConfig& config, const MpcProblem* problem,
                                         int first, int count, const Qp* setup_qp) {
  if (first < 0 || count < 1 || first + count > seq.steps()) {
    throw InputError("bench.trace_step", "steps " + std::to_string(first) + ".." + std::to_string(first + count - 1) +
                                             " are outside the sequence's " + std::to_string(seq.steps()) + " steps");
  }
  const std::unique_ptr<QpSolver> solver = make_solver(config, problem);
  const SolveStatus setup = solver->setup(setup_qp ? *setup_qp : seq.first);
  if (setup == SolveStatus::invalid_input || setup == SolveStatus::non_convex) {
    throw InputError("bench.solver", std::string(solver->name()) + " setup failed: " + to_string(setup));
  }
  std::vector<TracedStep> out;
  Eigen::VectorXd Px(seq.n());
  for (int k = 0; k < first + count; ++k) {
    solver->record_iterations(k >= first);
    solver->update_q(seq.q.col(k));
    solver->update_bounds(seq.l.col(k), seq.u.col(k));
    const QpResult& r = solver->solve();
    if (k < first) continue;
    TracedStep s;
    s.step = k;
    s.status = r.status;
    s.iterations = r.iterations;
    symmetric_upper_multiply(seq.first.P, r.x, Px);
    s.objective = 0.5 * r.x.dot(Px) + seq.q.col(k).dot(r.x);
    s.info = solver->info();
    const IterationLog& log = solver->iteration_log();
    s.records.assign(log.begin(), log.end());
    s.dropped = log.dropped();
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<TracedStep> trace_session_iterations(const Session& session, const std::string& solver, int first,
                                                 int count) {
  const QpSequence seq = record_qp_sequence(session, first + count);
  const Scenario scenario = build_scenario(session);
  SolverConfig config = session.controller.solver;
  if (!solver.empty()) config.name = solver;
  const QpBuilder controller_qp(scenario.problem);  // what MpcController sets its solver up with
  return trace_iterations(seq, config, &scenario.problem, first, count, &controller_qp.qp());
}

namespace {

std::string number(const char* format, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

std::string format_step_summary(const TracedStep& s) {
  std::string out = "step " + std::to_string(s.step) + ": " + to_string(s.status) + ", " +
                    std::to_string(s.iterations) + " iterations, objective " + number("%.10g", s.objective);
  for (const auto& [name, value] : info_fields(s.info)) out += ", " + std::string(name) + " " + number("%.6g", value);
  if (s.dropped > 0) out += " (" + std::to_string(s.dropped) + " records dropped)";
  return out;
}

IterationTable iteration_table(const TracedStep& s) {
  struct Column {
    const char* head;
    double IterationRecord::*field;
  };
  static const Column columns[] = {
      {"prim res", &IterationRecord::primal_residual},
      {"dual res", &IterationRecord::dual_residual},
      {"gap", &IterationRecord::gap},
      {"mu", &IterationRecord::mu},
      {"rho", &IterationRecord::rho},
      {"step", &IterationRecord::step},
      {"dual step", &IterationRecord::dual_step},
  };
  auto any = [&](auto has) { return std::any_of(s.records.begin(), s.records.end(), has); };
  // Only the columns this solver fills.
  std::vector<const Column*> shown;
  for (const Column& c : columns) {
    if (any([&](const IterationRecord& r) { return !std::isnan(r.*c.field); })) shown.push_back(&c);
  }
  const bool active = any([](const IterationRecord& r) { return r.active >= 0; });
  const bool events = any([](const IterationRecord& r) { return r.event[0] != '\0'; });
  IterationTable t;
  t.header.push_back("it");
  for (const Column* c : shown) t.header.push_back(c->head);
  if (active) t.header.push_back("active");
  if (events) t.header.push_back("event");
  for (const IterationRecord& r : s.records) {
    std::vector<std::string> row{std::to_string(r.iteration)};
    for (const Column* c : shown) row.push_back(std::isnan(r.*c->field) ? "-" : number("%.3e", r.*c->field));
    if (active) row.push_back(r.active >= 0 ? std::to_string(r.active) : "-");
    if (events) row.push_back(r.event);
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::string format_iteration_table(const TracedStep& s) {
  const IterationTable t = iteration_table(s);
  std::vector<std::size_t> width(t.header.size());
  for (std::size_t c = 0; c < t.header.size(); ++c) {
    width[c] = std::max<std::size_t>(c == 0 ? 6 : 10, t.header[c].size());
    for (const auto& row : t.rows) width[c] = std::max(width[c], row[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    std::string out;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (c > 0) out += ' ';
      const std::string pad(width[c] - cells[c].size(), ' ');
      out += t.header[c] == "event" ? cells[c] + pad : pad + cells[c];  // events left-aligned
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    return out + '\n';
  };
  std::string out = line(t.header);
  for (const auto& row : t.rows) out += line(row);
  if (t.rows.empty()) out += "     (no iterations)\n";
  return out;
}

}  // namespace mpc
