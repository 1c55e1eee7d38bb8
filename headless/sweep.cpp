// `mpcstudio-headless sweep SESSION --param KEY --from A --to B --steps N`: a parameter sweep
// over any session key. Each value is set in the session file's text through the engine's
// key-path API (SessionEditor), which reads the whole session again, so every key the session
// format knows can be swept and a bad key or value is the session's own error naming the key path.
#include "sweep.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "exit_codes.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/session/session_keys.hpp"
#include "run_control.hpp"

namespace mpc::cli {
namespace {

constexpr double kDefaultTolerance = 0.05;  ///< fraction of the reference's range over the run

/// Shortest text that reads back to v; whole numbers without a decimal point (integer keys
/// such as controller.horizon read them).
std::string format_value(double v) {
  if (v == std::round(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string fixed(double v, int width, int precision = 4) {
  char buf[64];
  if (!std::isfinite(v))
    std::snprintf(buf, sizeof buf, "%*s", width, std::isnan(v) ? "nan" : "inf");
  else
    std::snprintf(buf, sizeof buf, "%*.*g", width, precision, v);
  return buf;
}

std::string right(const std::string& s, int width) {
  return s.size() >= static_cast<std::size_t>(width) ? s
                                                     : std::string(static_cast<std::size_t>(width) - s.size(), ' ') + s;
}

struct Row {
  double value = 0;
  std::string text;
  bool success = false;
  double rmse = 0, max_err = 0, final_err = 0, tol = 0, max_u = 0, seconds = 0;
  int state_violations = 0, input_violations = 0, fallbacks = 0, failed_solves = 0;
  double max_state_violation = 0;
  bool finite = true;
};

/// Index of the state whose tracking is judged, and how it was chosen.
int judged_state(const Session& s, const Trace& trace, const std::string& requested, std::string& why) {
  const auto& names = trace.state_names;
  auto find = [&](const std::string& n) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return static_cast<int>(i);
    return -1;
  };
  if (!requested.empty()) {
    const int i = find(requested);
    if (i < 0) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InputError("--state", "unknown state '" + requested + "'; states: " + list);
    }
    why = "--state";
    return i;
  }
  if (!s.reference.state.empty() && find(s.reference.state) >= 0) {
    why = "reference.state";
    return find(s.reference.state);
  }
  if (!s.reference.states.empty() && find(s.reference.states.front()) >= 0) {
    why = "reference.states[0]";
    return find(s.reference.states.front());
  }
  for (int i = 0; i < trace.nx; ++i) {
    if (trace.steps() > 0 && trace.x_ref.row(i).maxCoeff() > trace.x_ref.row(i).minCoeff()) {
      why = "first state whose reference moves";
      return i;
    }
  }
  why = "first state (the reference is constant)";
  return 0;
}

void check_args(const SweepArgs& a) {
  if (a.steps < 1) throw InputError("--steps", "must be >= 1, got " + std::to_string(a.steps));
  if (!std::isfinite(a.from) || !std::isfinite(a.to)) throw InputError("--from/--to", "must be finite numbers");
  if (!(a.bound_tolerance >= 0) || !std::isfinite(a.bound_tolerance))
    throw InputError("--bound-tolerance", "must be a finite number >= 0");
  if (!std::isfinite(a.scale) || a.scale == 0.0) throw InputError("--scale", "must be a finite non-zero number");
  if (a.steps == 1 && a.from != a.to)
    throw InputError("--steps", "1 value runs --from only; give --steps >= 2 to reach --to");
  parse_key_path(a.param, "--param");
}

/// The session file's text with the --set overrides applied.
SessionEditor session_with_overrides(const SweepArgs& a) {
  SessionEditor editor(read_file(a.session), a.session);
  for (const std::string& kv : a.set) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError("--set", "expected KEY=VALUE (e.g. simulation.duration=2), got '" + kv + "'");
    const std::string key = kv.substr(0, eq);
    if (key == a.param) throw InputError("--set " + key, "is the swept key; drop it from --set");
    editor.set(key, kv.substr(eq + 1));
  }
  return editor;
}

std::vector<double> sweep_values(const SweepArgs& a) {
  std::vector<double> values;
  for (int i = 0; i < a.steps; ++i)
    values.push_back(i + 1 == a.steps ? a.to : a.from + (a.to - a.from) * i / std::max(a.steps - 1, 1));
  return values;
}

/// One session per value, every one read before anything runs: a bad key or value stops the
/// sweep at once.
std::vector<Session> sessions_for(const SweepArgs& a, const SessionEditor& base, const std::vector<double>& values) {
  const std::string source_dir = std::filesystem::path(a.session).parent_path().string();
  std::vector<Session> sessions;
  for (double v : values) {
    SessionEditor editor = base;
    const std::string written = format_value(a.scale * v);
    editor.set(a.param, written);
    Session s = editor.session(a.session + " with " + a.param + " = " + written);
    s.source_dir = source_dir;
    sessions.push_back(std::move(s));
  }
  return sessions;
}

void print_header(const SweepArgs& a, const Session& s0, std::size_t count) {
  std::cout << "sweep " << a.param << " over " << count << " values from " << format_value(a.from) << " to "
            << format_value(a.to) << "  (" << a.session << ": model " << s0.model << ", N = " << s0.controller.horizon
            << ", dt = " << s0.controller.dt << " s, solver " << s0.controller.solver.name << ", "
            << s0.simulation.duration << " s, " << s0.simulation.plant << " plant)\n";
  if (a.scale != 1.0)
    std::cout << "values are written as " << a.param << " = " << format_value(a.scale) << " x value (--scale)\n";
}

/// The tracked state, the success rule and the column titles, printed before the first row.
void print_legend(const SweepArgs& a, const std::string& judged_name, const std::string& why, int width) {
  std::cout << "tracked state: " << judged_name << " (" << why << ")\n"
            << "success = "
            << (a.bound_tolerance > 0
                    ? "no state or input beyond its bound by more than " + format_value(a.bound_tolerance) +
                          " (--bound-tolerance)"
                    : std::string("no state or input bound violated (state_violations = input_violations = 0)"))
            << ", every "
               "state finite, and the final |"
            << judged_name << " - ref| <= tol, with tol = "
            << (a.tolerance >= 0 ? format_value(a.tolerance) + " (--tolerance)"
                                 : std::to_string(static_cast<int>(kDefaultTolerance * 100)) +
                                       " % of the reference's range over the run")
            << "\n\n";
  std::cout << right(a.param, width)
            << " | ok  |     rmse |  max|err| | final|err| |      tol |   max|u| |   x viol (max) | u viol | fallbacks "
               "| failed | run [s]\n";
}

/// The row of one run: tracking of state `judged`, bounds and failures, and the verdict.
Row judge_run(const SweepArgs& a, double value, const RunResult& run, int judged, double seconds) {
  const Trace& tr = run.trace;
  const Metrics& m = run.metrics;
  Row r;
  r.value = value;
  r.text = format_value(value);
  const auto j = static_cast<Eigen::Index>(judged);
  const int last = tr.steps() - 1;
  r.rmse = m.rmse.size() > j ? m.rmse(j) : 0.0;
  r.max_err = m.max_abs_error.size() > j ? m.max_abs_error(j) : 0.0;
  r.final_err = last >= 0 ? std::abs(tr.x(j, last) - tr.x_ref(j, last)) : 0.0;
  const double range = last >= 0 ? tr.x_ref.row(j).maxCoeff() - tr.x_ref.row(j).minCoeff() : 0.0;
  r.tol = a.tolerance >= 0 ? a.tolerance : (range > 0 ? kDefaultTolerance * range : kDefaultTolerance);
  r.max_u = m.max_abs_u.size() > 0 ? m.max_abs_u.maxCoeff() : 0.0;
  r.state_violations = m.state_violations;
  r.max_state_violation = m.max_state_violation;
  r.input_violations = m.input_violations;
  r.fallbacks = m.fallbacks;
  r.failed_solves = m.failed_solves;
  r.finite = tr.x.allFinite();
  r.seconds = seconds;
  const bool bounds_ok = a.bound_tolerance > 0
                             ? m.max_state_violation <= a.bound_tolerance && m.max_input_violation <= a.bound_tolerance
                             : r.state_violations == 0 && r.input_violations == 0;
  r.success = r.finite && bounds_ok && r.final_err <= r.tol;
  return r;
}

void print_row(const Row& r, int width) {
  std::cout << right(r.text, width) << " | " << (r.success ? "yes" : "no ") << " | " << fixed(r.rmse, 8) << " | "
            << fixed(r.max_err, 9) << " | " << fixed(r.final_err, 10) << " | " << fixed(r.tol, 8) << " | "
            << fixed(r.max_u, 8) << " | " << right(std::to_string(r.state_violations), 4) << " ("
            << fixed(r.max_state_violation, 7, 2) << ") | " << right(std::to_string(r.input_violations), 6) << " | "
            << right(std::to_string(r.fallbacks), 9) << " | " << right(std::to_string(r.failed_solves), 6) << " | "
            << fixed(r.seconds, 7, 3) << (r.finite ? "" : "  (state not finite)") << "\n"
            << std::flush;
}

/// Runs every session and prints its row (the legend before the first). Ctrl+C ends the sweep
/// with the rows of the values done (the value it stopped in is dropped).
std::vector<Row> run_sweep(const SweepArgs& a, const std::vector<Session>& sessions, const std::vector<double>& values,
                           const InterruptGuard& interrupt) {
  const int width = std::max(14, static_cast<int>(a.param.size()));
  std::vector<Row> rows;
  int judged = -1;
  const RunControl control = interrupt.control("sweep");
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const RunResult run = run_session(sessions[i], control);
    if (run.stopped) break;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (judged < 0) {
      std::string why;
      judged = judged_state(sessions[i], run.trace, a.state, why);
      print_legend(a, run.trace.state_names[static_cast<std::size_t>(judged)], why, width);
    }
    rows.push_back(judge_run(a, values[i], run, judged, secs));
    print_row(rows.back(), width);
  }
  return rows;
}

/// The largest value such that it and every smaller value in the sweep succeeded.
void print_largest_tracked(const std::vector<Row>& rows) {
  std::vector<const Row*> sorted;
  for (const Row& r : rows) sorted.push_back(&r);
  std::stable_sort(sorted.begin(), sorted.end(), [](const Row* x, const Row* y) { return x->value < y->value; });
  const Row* best = nullptr;
  for (const Row* r : sorted) {
    if (!r->success) break;
    best = r;
  }
  if (best)
    std::cout << "\nlargest value tracked: " << best->text << "\n";
  else
    std::cout << "\nlargest value tracked: none (the smallest value, " << sorted.front()->text << ", failed)\n";
}

void write_csv(const std::string& path, const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "value,success,rmse,max_abs_error,final_abs_error,tolerance,max_abs_u,state_violations,max_state_violation,"
       "input_violations,"
       "fallbacks,failed_solves,run_s\n";
  char buf[512];
  for (const Row& r : rows) {
    std::snprintf(buf, sizeof buf, "%s,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%d,%d,%d,%.6g\n", r.text.c_str(),
                  r.success ? 1 : 0, r.rmse, r.max_err, r.final_err, r.tol, r.max_u, r.state_violations,
                  r.max_state_violation, r.input_violations, r.fallbacks, r.failed_solves, r.seconds);
    o << buf;
  }
  write_file_atomic(path, o.str());
  std::cout << "table: " << path << "\n";
}

}  // namespace

int cmd_sweep(const SweepArgs& a) {
  check_args(a);
  const SessionEditor base = session_with_overrides(a);
  const std::vector<double> values = sweep_values(a);
  const std::vector<Session> sessions = sessions_for(a, base, values);
  print_header(a, sessions.front(), values.size());
  const InterruptGuard interrupt;
  const std::vector<Row> rows = run_sweep(a, sessions, values, interrupt);
  print_largest_tracked(rows);
  if (!a.csv.empty()) write_csv(a.csv, rows);
  if (interrupt.interrupted()) {
    std::cerr << "interrupted after " << rows.size() << " of " << values.size() << " values; the table holds those\n";
    return kExitInterrupted;
  }
  return kExitOk;
}

}  // namespace mpc::cli
