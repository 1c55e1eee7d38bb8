// `mpcstudio-headless sweep SESSION --param KEY --from A --to B --steps N`: a parameter sweep
// over any session key. Each value is written into the session's YAML tree and the text is
// parsed again by parse_session, so every key the session format knows can be swept and a bad
// key or value is the session's own error naming the key path.
#include "sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"

namespace mpc::cli {
namespace {

constexpr double kDefaultTolerance = 0.05;  ///< fraction of the reference's range over the run

/// One step of a key path: a mapping key or a list index.
struct KeyStep {
  std::string key;  ///< empty for an index
  std::size_t index = 0;
};

/// "controller.Q[0]" -> {controller}, {Q}, {[0]}. `what` names the option in errors.
std::vector<KeyStep> parse_key_path(const std::string& path, const std::string& what) {
  std::vector<KeyStep> out;
  std::size_t i = 0;
  auto bad = [&](const std::string& why) {
    throw InputError(what, "bad key path '" + path + "': " + why +
                               " (write it like reference.size, controller.Q[0], model.parameters.cart_mass)");
  };
  if (path.empty()) bad("empty");
  while (i < path.size()) {
    const std::size_t end = path.find_first_of(".[", i);
    const std::string key = path.substr(i, end == std::string::npos ? std::string::npos : end - i);
    if (key.empty()) bad("empty key at position " + std::to_string(i + 1));
    out.push_back({key, 0});
    i = end == std::string::npos ? path.size() : end;
    while (i < path.size() && path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos) bad("unclosed '['");
      std::size_t index = 0;
      const char* first = path.data() + i + 1;
      const char* last = path.data() + close;
      const auto r = std::from_chars(first, last, index);
      if (first == last || r.ec != std::errc() || r.ptr != last) bad("index must be a number");
      out.push_back({"", index});
      i = close + 1;
    }
    if (i < path.size()) {
      if (path[i] != '.') bad("expected '.' or '[' after ']'");
      ++i;
      if (i == path.size()) bad("ends with '.'");
    }
  }
  return out;
}

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "empty";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  if (n.IsMap()) return "a mapping";
  return "'" + n.Scalar() + "'";
}

/// Writes `value` at `path` in `root`; missing mapping keys are created (parse_session then
/// decides whether the key exists in the session format). List indices must exist.
void set_key(YAML::Node root, const std::string& path, const YAML::Node& value) {
  const std::vector<KeyStep> steps = parse_key_path(path, path);
  YAML::Node cur;
  cur.reset(root);
  std::string at;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const KeyStep& st = steps[s];
    const bool last = s + 1 == steps.size();
    YAML::Node next;
    if (!st.key.empty()) {
      if (cur.IsSequence()) throw InputError(at, "is a list; index it (" + at + "[0]) instead of ." + st.key);
      if (cur.IsScalar()) throw InputError(at, "is a value (" + describe(cur) + "), it has no key '" + st.key + "'");
      at = at.empty() ? st.key : at + "." + st.key;
      if (last) {
        if (cur[st.key].IsMap()) throw InputError(at, "is a mapping; sweep one of its values (" + at + ".<key>)");
        if (cur[st.key].IsSequence() && !value.IsSequence())
          throw InputError(at, "is " + describe(cur[st.key]) + "; sweep one entry (" + at + "[0])");
        cur[st.key] = value;
        return;
      }
      if (!cur[st.key].IsDefined() || cur[st.key].IsNull()) cur[st.key] = YAML::Node(YAML::NodeType::Map);
      next.reset(cur[st.key]);
    } else {
      const std::string here = at + "[" + std::to_string(st.index) + "]";
      if (!cur.IsSequence()) throw InputError(here, "is not a list (" + at + " is " + describe(cur) + ")");
      if (st.index >= cur.size())
        throw InputError(here, "index out of range: " + at + " has " + std::to_string(cur.size()) + " entries");
      at = here;
      if (last) {
        if (cur[st.index].IsSequence() && !value.IsSequence())
          throw InputError(at, "is " + describe(cur[st.index]) + "; sweep one entry (" + at + "[0])");
        cur[st.index] = value;
        return;
      }
      next.reset(cur[st.index]);
    }
    cur.reset(next);
  }
}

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

}  // namespace

int cmd_sweep(const SweepArgs& a) {
  if (a.steps < 1) throw InputError("--steps", "must be >= 1, got " + std::to_string(a.steps));
  if (!std::isfinite(a.from) || !std::isfinite(a.to)) throw InputError("--from/--to", "must be finite numbers");
  if (!(a.bound_tolerance >= 0) || !std::isfinite(a.bound_tolerance))
    throw InputError("--bound-tolerance", "must be a finite number >= 0");
  if (!std::isfinite(a.scale) || a.scale == 0.0) throw InputError("--scale", "must be a finite non-zero number");
  if (a.steps == 1 && a.from != a.to)
    throw InputError("--steps", "1 value runs --from only; give --steps >= 2 to reach --to");
  parse_key_path(a.param, "--param");

  YAML::Node root;
  try {
    root = YAML::Load(read_file(a.session));
  } catch (const YAML::Exception& e) {
    throw InputError(a.session, std::string("not valid YAML: ") + e.what());
  }
  if (!root.IsMap()) throw InputError(a.session, "expected a session (a YAML mapping)");
  for (const std::string& kv : a.set) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError("--set", "expected KEY=VALUE (e.g. simulation.duration=2), got '" + kv + "'");
    const std::string key = kv.substr(0, eq);
    if (key == a.param) throw InputError("--set " + key, "is the swept key; drop it from --set");
    YAML::Node value;
    try {
      value = YAML::Load(kv.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw InputError("--set " + key, std::string("value is not valid YAML: ") + e.what());
    }
    set_key(root, key, value);
  }

  std::vector<double> values;
  for (int i = 0; i < a.steps; ++i)
    values.push_back(i + 1 == a.steps ? a.to : a.from + (a.to - a.from) * i / std::max(a.steps - 1, 1));
  const std::string source_dir = std::filesystem::path(a.session).parent_path().string();
  auto session_for = [&](double v) {
    YAML::Node copy = YAML::Clone(root);
    const std::string written = format_value(a.scale * v);
    set_key(copy, a.param, YAML::Node(written));
    YAML::Emitter out;
    out << copy;
    Session s = parse_session(out.c_str(), a.session + " with " + a.param + " = " + written);
    s.source_dir = source_dir;
    return s;
  };
  // Every value parsed first: a bad key or value stops the sweep before anything runs.
  std::vector<Session> sessions;
  for (double v : values) sessions.push_back(session_for(v));

  const Session& s0 = sessions.front();
  std::cout << "sweep " << a.param << " over " << values.size() << " values from " << format_value(a.from) << " to "
            << format_value(a.to) << "  (" << a.session << ": model " << s0.model << ", N = " << s0.controller.horizon
            << ", dt = " << s0.controller.dt << " s, solver " << s0.controller.solver.name << ", "
            << s0.simulation.duration << " s, " << s0.simulation.plant << " plant)\n";
  if (a.scale != 1.0)
    std::cout << "values are written as " << a.param << " = " << format_value(a.scale) << " x value (--scale)\n";

  const int width = std::max(14, static_cast<int>(a.param.size()));
  std::vector<Row> rows;
  int judged = -1;
  std::string judged_name, why;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const RunResult run = run_session(sessions[i]);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Trace& tr = run.trace;
    const Metrics& m = run.metrics;
    if (judged < 0) {
      judged = judged_state(sessions[i], tr, a.state, why);
      judged_name = tr.state_names[static_cast<std::size_t>(judged)];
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
      std::cout
          << right(a.param, width)
          << " | ok  |     rmse |  max|err| | final|err| |      tol |   max|u| |   x viol (max) | u viol | fallbacks "
             "| failed | run [s]\n";
    }
    Row r;
    r.value = values[i];
    r.text = format_value(values[i]);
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
    r.seconds = secs;
    const bool bounds_ok =
        a.bound_tolerance > 0 ? m.max_state_violation <= a.bound_tolerance && m.max_input_violation <= a.bound_tolerance
                              : r.state_violations == 0 && r.input_violations == 0;
    r.success = r.finite && bounds_ok && r.final_err <= r.tol;
    std::cout << right(r.text, width) << " | " << (r.success ? "yes" : "no ") << " | " << fixed(r.rmse, 8) << " | "
              << fixed(r.max_err, 9) << " | " << fixed(r.final_err, 10) << " | " << fixed(r.tol, 8) << " | "
              << fixed(r.max_u, 8) << " | " << right(std::to_string(r.state_violations), 4) << " ("
              << fixed(r.max_state_violation, 7, 2) << ") | " << right(std::to_string(r.input_violations), 6) << " | "
              << right(std::to_string(r.fallbacks), 9) << " | " << right(std::to_string(r.failed_solves), 6) << " | "
              << fixed(r.seconds, 7, 3) << (r.finite ? "" : "  (state not finite)") << "\n"
              << std::flush;
    rows.push_back(r);
  }

  // Largest value such that it and every smaller value in the sweep succeeded.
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

  if (!a.csv.empty()) {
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
    write_file_atomic(a.csv, o.str());
    std::cout << "table: " << a.csv << "\n";
  }
  return 0;
}

}  // namespace mpc::cli
