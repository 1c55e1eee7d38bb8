#include "commands.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <utility>

#include "exit_codes.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/io/export.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/session/session_template.hpp"
#include "mpc/session/store.hpp"
#include "mpc/sim/model_check.hpp"
#include "offscreen.hpp"
#include "run_control.hpp"

namespace mpc::cli {

namespace {

/// At most one of a run's outputs may be "-" (stdout); the messages then go to stderr.
std::ostream& run_messages(const RunArgs& a) {
  int to_stdout = 0;
  for (const std::string* path : {&a.csv, &a.json, &a.plans}) to_stdout += *path == "-";
  if (to_stdout > 1) throw InputError("--csv/--json/--plans", "only one of them can be '-' (stdout)");
  if (a.plot == "-") throw InputError("--plot", "a PNG is written to a file; give a path");
  return to_stdout ? std::cerr : std::cout;
}

/// "20240131T120000Z": now, UTC, for the names of kept runs.
std::string utc_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y%m%dT%H%M%SZ", &tm);
  return buffer;
}

/// Writes beside the store what --json and --csv did not already write; says where each is.
std::string keep_run(const RunArgs& a, const std::string& json, const std::string& trace_csv) {
  const std::string stem = a.store + ".unsaved-" + utc_stamp() + "-" + std::to_string(::getpid());
  std::string metrics = a.json, trace = a.csv;
  if (metrics.empty()) {
    metrics = stem + ".json";
    write_file_atomic(metrics, json + "\n");
  }
  if (trace.empty()) {
    trace = stem + ".csv";
    write_file_atomic(trace, trace_csv);
  }
  const auto where = [](const std::string& path) { return path == "-" ? std::string("on stdout") : "in " + path; };
  return "metrics " + where(metrics) + ", trace " + where(trace);
}

/// The revision and its run, in one transaction. A store that stays busy loses nothing: the run
/// is kept in files and the BusyError says where.
void store_run(const RunArgs& a, SessionStore& store, const Session& session, const std::string& json,
               const std::string& trace_csv, std::ostream& msg) {
  try {
    const SavedRun saved =
        store.save_run(session.name, session_to_yaml(session), "headless run " + a.session, json, trace_csv);
    msg << "store: " << a.store << " (session '" << session.name << "', revision " << saved.revision << ", run "
        << saved.run << ")\n";
  } catch (const BusyError& busy) {
    std::string kept;
    try {
      kept = "the run was not stored but kept: " + keep_run(a, json, trace_csv);
    } catch (const InputError& e) {
      kept = std::string("the run was not stored, and keeping it in a file failed too: ") + e.what();
    }
    throw BusyError(std::string(busy.what()) + "; " + kept);
  }
}

/// Writes what the run was asked for (--csv, --plans, --json, --plot, and the store when given)
/// from its trace.
void write_run_outputs(const RunArgs& a, const Session& session, const Scenario& scenario, const Trace& trace,
                       const Metrics& metrics, const std::vector<int>& plan_steps, SessionStore* store,
                       std::ostream& msg) {
  std::string trace_csv;
  if (!a.csv.empty() || store) {
    std::ostringstream o;
    trace.write_csv(o);
    trace_csv = o.str();
  }
  if (!a.csv.empty()) {
    write_output(a.csv, trace_csv);
    if (a.csv != "-") msg << "trace: " << a.csv << "\n";
  }
  if (!a.plans.empty()) {
    std::ostringstream o;
    trace.write_plans_csv(o, plan_steps);
    write_output(a.plans, std::move(o).str());  // no second copy of a large file
    if (a.plans != "-")
      msg << "plans: " << a.plans << " ("
          << (plan_steps.empty() ? "every step" : std::to_string(plan_steps.size()) + " steps") << ")\n";
  }
  const std::string json = metrics_to_json(metrics);
  if (!a.json.empty()) {
    write_output(a.json, metrics_to_json(metrics, trace, 0) + "\n");
    if (a.json != "-") msg << "metrics: " << a.json << "\n";
  }
  if (!a.plot.empty()) {
    gui::render_plots_png(trace, scenario.problem, a.plot);
    msg << "plot: " << a.plot << "\n";
  }
  if (store) store_run(a, *store, session, json, trace_csv, msg);
}

}  // namespace

int cmd_run(const RunArgs& a) {
  std::ostream& msg = run_messages(a);
  const Session session = load_session(a.session);
  const Scenario scenario = build_scenario(session);
  Simulator sim(scenario);
  if (!a.plan_steps.empty() && a.plans.empty()) throw InputError("--plan-steps", "needs --plans FILE to write them to");
  const std::vector<int> plan_steps =
      a.plan_steps.empty() ? std::vector<int>{} : parse_step_list(a.plan_steps, sim.trace().steps(), "--plan-steps");
  // Opened before the simulation, so a store that cannot be used fails in a moment, not after it.
  std::optional<SessionStore> store;
  if (!a.store.empty())
    store.emplace(a.store, StoreAccess::read_write, std::chrono::milliseconds(std::llround(a.store_wait * 1000.0)));
  const InterruptGuard interrupt;
  const Trace& trace = sim.run(interrupt.control(session.name, a.progress));
  const bool interrupted = trace.steps() < sim.planned_steps();
  const Metrics metrics = compute_metrics(trace, scenario.problem);
  if (!a.quiet) {
    msg << session.name << " (" << a.session << "): " << trace.steps() << " steps of " << trace.dt
        << " s, N = " << trace.horizon << ", solver " << session.controller.solver.name << "\n"
        << metrics_table(metrics);
  }
  std::vector<int> kept_plan_steps;  // an interrupted run writes the requested plans it reached
  for (const int k : plan_steps)
    if (k < trace.steps()) kept_plan_steps.push_back(k);
  SessionStore* to_store = interrupted ? nullptr : store ? &*store : nullptr;  // the store holds whole runs only
  write_run_outputs(a, session, scenario, trace, metrics, kept_plan_steps, to_store, msg);
  if (interrupted) {
    std::cerr << "interrupted after " << trace.steps() << " of " << sim.planned_steps()
              << " steps; the outputs hold the steps done" << (a.store.empty() ? "" : " (not stored)") << "\n";
    return kExitInterrupted;
  }
  if (metrics.failed()) {
    for (const std::string& f : metrics.failures) std::cerr << "error: the run failed: " << f << "\n";
    return kExitRunFailed;
  }
  return kExitOk;
}

int cmd_check(const CheckArgs& a) {
  const ModelReport report = check_model(build_scenario(load_session(a.session)));
  std::cout << model_report_text(report);
  if (!a.json.empty()) {
    write_file_atomic(a.json, model_report_json(report) + "\n");
    std::cout << "report: " << a.json << "\n";
  }
  return 0;
}

int cmd_new(const NewArgs& a) {
  if (a.linear == a.nonlinear)
    throw InputError("--linear/--nonlinear", "give one of them: the kind of model to start from");
  const std::string text =
      session_template(a.linear ? TemplateKind::linear : TemplateKind::nonlinear, a.states, a.inputs);
  if (a.output == "-") {
    std::cout << text;
    return 0;
  }
  if (!a.force && std::filesystem::exists(a.output))
    throw InputError("-o", a.output + " exists; choose another file or pass --force to overwrite it");
  write_file_atomic(a.output, text);
  std::cout << "wrote " << a.output << " (" << (a.linear ? "linear" : "nonlinear") << ", " << a.states << " states, "
            << a.inputs << " inputs); try: mpcstudio-headless check " << a.output << "\n";
  return 0;
}

int cmd_export(const ExportArgs& a) {
  const ExportFormat format = parse_export_format(a.format);
  const Scenario scenario = build_scenario(load_session(a.session));
  const std::string text = export_controller(scenario, format);
  write_output(a.output, text);
  if (a.output != "-") std::cerr << "wrote " << a.output << " (" << a.format << ")\n";
  return 0;
}

int cmd_render(const RenderArgs& a) {
  const Session session = load_session(a.session);
  gui::RenderOptions opt;
  opt.width = a.width;
  opt.height = a.height;
  opt.cursor_time = a.cursor;
  gui::render_session_png(session, a.output, opt);
  std::cout << "rendered " << a.output << " (" << a.width << "x" << a.height << ")\n";
  return 0;
}

namespace {

/// Line diff (longest common subsequence); prints "-"/"+"/" " prefixed lines.
void print_diff(const std::string& a, const std::string& b) {
  auto lines = [](const std::string& s) {
    std::vector<std::string> out;
    std::istringstream in(s);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  };
  const auto A = lines(a), B = lines(b);
  const std::size_t n = A.size(), m = B.size();
  std::vector<std::vector<int>> L(n + 1, std::vector<int>(m + 1, 0));
  for (std::size_t i = n; i-- > 0;)
    for (std::size_t j = m; j-- > 0;) L[i][j] = A[i] == B[j] ? L[i + 1][j + 1] + 1 : std::max(L[i + 1][j], L[i][j + 1]);
  std::size_t i = 0, j = 0;
  while (i < n || j < m) {
    if (i < n && j < m && A[i] == B[j]) {
      std::cout << "  " << A[i++] << "\n";
      ++j;
    } else if (j < m && (i == n || L[i][j + 1] >= L[i + 1][j])) {
      std::cout << "+ " << B[j++] << "\n";
    } else {
      std::cout << "- " << A[i++] << "\n";
    }
  }
}

}  // namespace

int cmd_sessions(const SessionsArgs& a) {
  SessionStore store(a.store, StoreAccess::read_only);  // list, show and diff never create a file
  if (a.action == "list") {
    for (const auto& name : store.sessions()) {
      const auto revs = store.revisions(name);
      std::cout << name << "  (" << revs.size() << " revisions";
      if (!revs.empty()) std::cout << ", latest " << revs.back().id << " at " << revs.back().created;
      std::cout << ")\n";
    }
  } else if (a.action == "show") {
    if (a.name.empty()) throw InputError("--name", "required for 'sessions show'");
    for (const auto& r : store.revisions(a.name)) {
      std::cout << "revision " << r.id << "  parent " << (r.parent ? std::to_string(*r.parent) : "-") << "  "
                << r.created << "  " << r.note << "  runs " << store.runs(r.id).size() << "\n";
    }
  } else {
    if (!a.rev_a || !a.rev_b) throw InputError("--a/--b", "'sessions diff' needs two revision ids");
    print_diff(store.revision(a.rev_a).yaml, store.revision(a.rev_b).yaml);
  }
  return 0;
}

}  // namespace mpc::cli
