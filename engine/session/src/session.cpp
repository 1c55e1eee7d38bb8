// Session files: YAML text <-> Session, with validation against the model registry.
//
// [SECTION] Scalars and messages
// [SECTION] Reading the YAML tree (types, sizes, unknown keys)
// [SECTION] Validation of values (validate_session)
// [SECTION] Locating an error in the file
// [SECTION] Writing canonical YAML (session_to_yaml)
// [SECTION] Public functions
#include "mpc/models/builtin.hpp"
#include "mpc/session/session.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/sim/loop_estimator.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {
namespace {

// -----------------------------------------------------------------------------------------
// [SECTION] Scalars and messages
// -----------------------------------------------------------------------------------------

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += sep;
    out += items[i];
  }
  return out;
}

std::string child_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string index_path(const std::string& parent, std::size_t i) { return parent + "[" + std::to_string(i) + "]"; }

/// Shortest text that reads back to the same double (plain decimals from 1e-5 to 1e16,
/// scientific notation outside); infinities and NaN in YAML spelling.
std::string format_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[400];
  const double a = std::abs(v);
  const auto fmt = (a == 0.0 || (a >= 1e-5 && a < 1e16)) ? std::chars_format::fixed : std::chars_format::general;
  const auto res = std::to_chars(buf, buf + sizeof buf, v, fmt);
  return std::string(buf, res.ptr);
}

/// How a node looks, for "got ..." in messages.
std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "'" + node.Scalar() + "'";
}

/// Strict YAML number: decimal or scientific notation, .inf/-.inf/.nan (any YAML case).
bool parse_double(const std::string& text, double& out) {
  static const std::set<std::string> pos_inf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const std::set<std::string> neg_inf = {"-.inf", "-.Inf", "-.INF"};
  static const std::set<std::string> nan = {".nan", ".NaN", ".NAN"};
  if (pos_inf.count(text)) {
    out = kInf;
    return true;
  }
  if (neg_inf.count(text)) {
    out = -kInf;
    return true;
  }
  if (nan.count(text)) {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  // from_chars also reads "inf" and "nan", which YAML does not: require a digit or a dot.
  const char* lead = (first != last && *first == '-') ? first + 1 : first;
  if (lead == last || !(std::isdigit(static_cast<unsigned char>(*lead)) || *lead == '.')) return false;
  const auto res = std::from_chars(first, last, out, std::chars_format::general);
  return res.ec == std::errc() && res.ptr == last;
}

/// Strict decimal integer (an optional sign and digits).
bool parse_integer(const std::string& text, long long& out) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  if (first == last) return false;
  const auto res = std::from_chars(first, last, out, 10);
  return res.ec == std::errc() && res.ptr == last;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Reading the YAML tree (types, sizes, unknown keys)
// -----------------------------------------------------------------------------------------

/// A key in a mapping; null values count as absent.
bool present(const YAML::Node& node) { return node.IsDefined() && !node.IsNull(); }

/// Throws for duplicate keys, keys that are not plain names and (if `allowed` is not empty)
/// keys not in `allowed`.
void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>& allowed) {
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (!it->first.IsScalar()) {
      throw InputError(path, "keys must be plain names, got " + describe(it->first) + " as a key");
    }
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) {
      throw InputError(child_path(path, key), "duplicate key; keep one of them");
    }
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw InputError(child_path(path, key), "unknown key; expected one of " + join(allowed));
    }
  }
}

YAML::Node require_map(const YAML::Node& node, const std::string& path, const std::string& hint) {
  if (!node.IsMap()) throw InputError(path, "expected a mapping (" + hint + "), got " + describe(node));
  return node;
}

YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& path, const std::string& hint) {
  const YAML::Node node = map[key];
  if (!present(node)) throw InputError(child_path(path, key), "missing; expected " + hint);
  return node;
}

double to_double(const YAML::Node& node, const std::string& path) {
  double v = 0.0;
  if (!node.IsScalar() || !parse_double(node.Scalar(), v)) {
    throw InputError(path, "expected a number, got " + describe(node));
  }
  return v;
}

long long to_integer(const YAML::Node& node, const std::string& path) {
  long long v = 0;
  if (!node.IsScalar() || !parse_integer(node.Scalar(), v)) {
    throw InputError(path, "expected an integer, got " + describe(node));
  }
  return v;
}

int to_int(const YAML::Node& node, const std::string& path) {
  const long long v = to_integer(node, path);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw InputError(path, "integer out of range, got " + describe(node));
  }
  return static_cast<int>(v);
}

bool to_bool(const YAML::Node& node, const std::string& path) {
  bool v = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, v)) {
    throw InputError(path, "expected true or false, got " + describe(node));
  }
  return v;
}

std::string to_string(const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) throw InputError(path, "expected a text value, got " + describe(node));
  return node.Scalar();
}

/// "4 entries (one per state: x, x_dot, theta, theta_dot)"
std::string entries_hint(std::size_t n, const std::vector<std::string>& names, const std::string& what) {
  return std::to_string(n) + " entries (one per " + what + ": " + join(names) + ")";
}

std::string weight_hint(std::size_t n, const std::vector<std::string>& names, const std::string& what) {
  return entries_hint(n, names, what) + " or a " + std::to_string(n) + "x" + std::to_string(n) + " matrix";
}

/// A list of n numbers (±.inf allowed; NaN is rejected later by validation).
std::vector<double> to_vector(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                              const std::string& what) {
  const std::size_t n = names.size();
  if (!node.IsSequence()) {
    throw InputError(path, "expected a list of " + entries_hint(n, names, what) + ", got " + describe(node));
  }
  if (node.size() != n) {
    throw InputError(path, "expected " + entries_hint(n, names, what) + ", got " + std::to_string(node.size()));
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = to_double(node[i], index_path(path, i));
  return out;
}

/// A weight: a diagonal list of n numbers or a full matrix written as n rows of n.
Eigen::MatrixXd to_weight(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                          const std::string& what) {
  const std::size_t n = names.size();
  const std::string hint = weight_hint(n, names, what);
  if (!node.IsSequence()) throw InputError(path, "expected " + hint + ", got " + describe(node));
  std::size_t rows = 0;
  for (std::size_t i = 0; i < node.size(); ++i) rows += node[i].IsSequence() ? 1 : 0;
  const Eigen::Index dim = static_cast<Eigen::Index>(n);
  if (rows == 0) {  // diagonal list
    if (node.size() != n) throw InputError(path, "expected " + hint + ", got " + std::to_string(node.size()));
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(dim, dim);
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      m(k, k) = to_double(node[i], index_path(path, i));
    }
    return m;
  }
  if (rows != node.size()) {
    throw InputError(path, "mixes numbers and rows; write either a diagonal list of " + entries_hint(n, names, what) +
                               " or " + std::to_string(n) + " rows of " + std::to_string(n));
  }
  if (node.size() != n) {
    throw InputError(path, "expected " + hint + ", got a matrix with " + std::to_string(node.size()) + " rows");
  }
  Eigen::MatrixXd m(dim, dim);
  for (std::size_t i = 0; i < n; ++i) {
    const YAML::Node row = node[i];
    const std::string row_path = index_path(path, i);
    if (row.size() != n) {
      throw InputError(row_path, "expected " + std::to_string(n) + " entries in each row of a " + std::to_string(n) +
                                     "x" + std::to_string(n) + " matrix, got " + std::to_string(row.size()));
    }
    for (std::size_t j = 0; j < n; ++j) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = to_double(row[j], index_path(row_path, j));
    }
  }
  return m;
}

/// A list of text values (names).
std::vector<std::string> to_names(const YAML::Node& node, const std::string& path, const std::string& hint) {
  if (!node.IsSequence()) throw InputError(path, "expected a list of " + hint + ", got " + describe(node));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < node.size(); ++i) out.push_back(to_string(node[i], index_path(path, i)));
  return out;
}

/// A rows x cols matrix written as `rows` lists of `cols` numbers (a gain: one row per input).
Eigen::MatrixXd to_matrix(const YAML::Node& node, const std::string& path, const std::vector<std::string>& row_names,
                          const std::string& row_what, const std::vector<std::string>& col_names,
                          const std::string& col_what) {
  const std::size_t rows = row_names.size(), cols = col_names.size();
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols) + " matrix (one row per " + row_what + ")";
  if (!node.IsSequence()) throw InputError(path, "expected a " + shape + ", got " + describe(node));
  bool any_row = false;
  for (std::size_t i = 0; i < node.size(); ++i) any_row = any_row || node[i].IsSequence();
  if (!any_row && node.size() > 0) {
    throw InputError(path, "expected a " + shape + ", got a flat list of " + std::to_string(node.size()) +
                               " numbers; write each row as a list, e.g. [[" + join(col_names) + "]]");
  }
  if (node.size() != rows) {
    throw InputError(path, "expected a " + shape + ", got " + std::to_string(node.size()) +
                               (node.size() == 1 ? " row" : " rows"));
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows; ++i) {
    const std::string row_path = index_path(path, i);
    if (!node[i].IsSequence()) {
      throw InputError(row_path, "expected a row of " + entries_hint(cols, col_names, col_what) + " (" + row_what +
                                     " " + row_names[i] + "), got " + describe(node[i]));
    }
    const std::vector<double> row = to_vector(node[i], row_path, col_names, col_what);
    for (std::size_t j = 0; j < cols; ++j) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j];
    }
  }
  return m;
}

const std::vector<std::string> kTopKeys = {"version",    "name",      "description", "model",
                                           "controller", "reference", "estimator",   "simulation"};
const std::vector<std::string> kModelKeys = {"name", "parameters"};
const std::vector<std::string> kControllerKeys = {"dt", "horizon", "Q",      "QN",      "R",
                                                  "bounds", "solver", "fallback", "decoupled"};
const std::vector<std::string> kFallbackKeys = {"kind", "gain"};
const std::vector<std::string> kFallbackKinds = {"hold", "pd"};
const std::vector<std::string> kBoundsKeys = {"state_min", "state_max", "input_min", "input_max"};
const std::vector<std::string> kSolverKeys = {"name", "settings"};
const std::vector<std::string> kReferenceFixedKeys = {"kind", "state", "states", "file", "base"};
const std::vector<std::string> kEstimatorKeys = {"kind",        "measured",      "measurement_noise", "process_noise",
                                                 "initial_std", "initial_error", "horizon",           "gate_probability",
                                                 "log"};
const std::vector<std::string> kLogKeys = {"time", "measurement", "input"};
const std::vector<std::string> kSimulationKeys = {"duration", "plant",      "initial_state", "seed",
                                                  "substeps", "inner_loop", "disturbance"};
const std::vector<std::string> kDisturbanceKeys = {"input_offset", "input_std", "state_std"};
const std::vector<std::string> kPlants = {"linear", "nonlinear"};

std::vector<std::string> parameter_names(const RobotModel& robot) {
  std::vector<std::string> names;
  const ModelParameters defaults = robot.default_parameters();
  for (const Parameter& p : defaults.items()) names.push_back(p.name);
  return names;
}

void read_version(const YAML::Node& root, Session& s) {
  const YAML::Node node = root["version"];
  if (!present(node)) return;  // files without a version are read as the current one
  const long long v = to_integer(node, "version");
  if (v < 1) throw InputError("version", "expected a positive integer, got " + describe(node));
  if (v > kSessionVersion) {
    throw InputError("version", "unsupported session version " + std::to_string(v) + " (this build reads " +
                                    std::to_string(kSessionVersion) + "); upgrade MPC Studio");
  }
  // Older versions would be upgraded here, one branch per version. Version 1 is the first.
  s.version = static_cast<int>(v);
}

const RobotModel& read_model(const YAML::Node& root, Session& s) {
  const YAML::Node model = require_map(
      required(root, "model", "", "model: {name: <robot>}; known robots: " + join(builtin_models().names())),
      "model", "name and optional parameters");
  check_keys(model, "model", kModelKeys);
  s.model = to_string(
      required(model, "name", "model", "a robot name, one of " + join(builtin_models().names())), "model.name");
  const RobotModel& robot = builtin_models().get(s.model, "model.name");
  const YAML::Node params = model["parameters"];
  if (present(params)) {
    require_map(params, "model.parameters", "parameter: value pairs");
    const std::vector<std::string> names = parameter_names(robot);
    check_keys(params, "model.parameters", names);
    for (auto it = params.begin(); it != params.end(); ++it) {
      const std::string name = it->first.Scalar();
      s.parameters[name] = to_double(it->second, "model.parameters." + name);
    }
  }
  return robot;
}

void read_solver(const YAML::Node& node, SolverConfig& solver) {
  const std::string path = "controller.solver";
  require_map(node, path, "name and settings");
  check_keys(node, path, kSolverKeys);
  if (present(node["name"])) solver.name = to_string(node["name"], path + ".name");
  const YAML::Node settings = node["settings"];
  if (!present(settings)) return;
  const std::string spath = path + ".settings";
  require_map(settings, spath, "setting: value pairs");
  // The selected solver's settings table decides which keys exist and their types.
  std::vector<std::string> keys;
  for (const auto& info : solver_settings(solver)) keys.push_back(info.name);
  if (keys.empty()) return;  // unknown solver name: reported by validate_solver with the known names
  check_keys(settings, spath, keys);
  for (const auto& info : solver_settings(solver)) {
    const YAML::Node v = settings[info.name];
    if (!present(v)) continue;
    const std::string key = spath + "." + info.name;
    double value = 0;
    switch (info.type) {
      case SettingType::real: value = to_double(v, key); break;
      case SettingType::integer: value = to_int(v, key); break;
      case SettingType::boolean: value = to_bool(v, key) ? 1.0 : 0.0; break;
    }
    set_solver_setting(solver, info.name, value);
  }
}

void read_controller(const YAML::Node& root, const RobotModel& robot, ControllerConfig& c) {
  const YAML::Node node = require_map(required(root, "controller", "", "controller: {dt, horizon, Q, QN, R}"),
                                      "controller", "dt, horizon, Q, QN, R, bounds, solver");
  check_keys(node, "controller", kControllerKeys);
  c.dt = to_double(required(node, "dt", "controller", "the control period in seconds (> 0), e.g. dt: 0.01"),
                   "controller.dt");
  c.horizon = to_int(required(node, "horizon", "controller", "the prediction horizon N (an integer >= 1)"),
                     "controller.horizon");
  const std::string q_hint = weight_hint(robot.state_names.size(), robot.state_names, "state");
  const std::string r_hint = weight_hint(robot.input_names.size(), robot.input_names, "input");
  c.Q = to_weight(required(node, "Q", "controller", "the state weight: " + q_hint), "controller.Q", robot.state_names,
                  "state");
  c.QN = to_weight(required(node, "QN", "controller", "the terminal state weight: " + q_hint), "controller.QN",
                   robot.state_names, "state");
  c.R = to_weight(required(node, "R", "controller", "the input weight: " + r_hint), "controller.R", robot.input_names,
                  "input");
  const YAML::Node bounds = node["bounds"];
  if (present(bounds)) {
    const std::string path = "controller.bounds";
    require_map(bounds, path, "state_min, state_max, input_min, input_max; each optional");
    check_keys(bounds, path, kBoundsKeys);
    const auto read = [&](const char* key, std::vector<double>& out, const std::vector<std::string>& names,
                          const char* what) {
      if (present(bounds[key])) out = to_vector(bounds[key], path + "." + key, names, what);
    };
    read("state_min", c.state_min, robot.state_names, "state");
    read("state_max", c.state_max, robot.state_names, "state");
    read("input_min", c.input_min, robot.input_names, "input");
    read("input_max", c.input_max, robot.input_names, "input");
  }
  if (present(node["solver"])) read_solver(node["solver"], c.solver);
  const YAML::Node fallback = node["fallback"];
  if (present(fallback)) {
    const std::string path = "controller.fallback";
    require_map(fallback, path, "kind: hold | pd, and for pd an optional gain");
    check_keys(fallback, path, kFallbackKeys);
    if (present(fallback["kind"])) c.fallback.kind = to_string(fallback["kind"], path + ".kind");
    if (present(fallback["gain"])) {
      c.fallback.gain =
          to_matrix(fallback["gain"], path + ".gain", robot.input_names, "input", robot.state_names, "state");
    }
  }
  if (present(node["decoupled"])) c.decoupled = to_bool(node["decoupled"], "controller.decoupled");
}

void read_reference(const YAML::Node& root, const RobotModel& robot, ReferenceConfig& r) {
  const YAML::Node node = root["reference"];
  if (!present(node)) return;
  require_map(node, "reference", "kind, state, base and the kind's parameters");
  check_keys(node, "reference", {});
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    const std::string path = "reference." + key;
    if (!present(it->second)) continue;
    if (key == "kind") {
      r.kind = to_string(it->second, path);
    } else if (key == "state") {
      r.state = to_string(it->second, path);
    } else if (key == "states") {
      r.states = to_names(it->second, path, "state names (" + join(robot.state_names) + ")");
    } else if (key == "file") {
      r.file = to_string(it->second, path);
    } else if (key == "base") {
      r.base = to_vector(it->second, path, robot.state_names, "state");
    } else {
      if (!it->second.IsScalar()) {
        throw InputError(path, "expected a number (reference parameters are numbers), got " + describe(it->second));
      }
      r.params[key] = to_double(it->second, path);
    }
  }
}

/// The states the estimator measures (all of them when `measured` is empty).
std::vector<std::string> measured_names(const EstimatorConfig& e, const RobotModel& robot) {
  return e.measured.empty() ? robot.state_names : e.measured;
}

void check_measured(const std::vector<std::string>& measured, const RobotModel& robot) {
  for (std::size_t i = 0; i < measured.size(); ++i) {
    const std::string& name = measured[i];
    if (std::find(robot.state_names.begin(), robot.state_names.end(), name) == robot.state_names.end()) {
      throw InputError(index_path("estimator.measured", i),
                       "unknown state '" + name + "'; expected one of " + join(robot.state_names));
    }
    if (std::find(measured.begin(), measured.begin() + static_cast<std::ptrdiff_t>(i), name) !=
        measured.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw InputError(index_path("estimator.measured", i), "state '" + name + "' is listed twice; list it once");
    }
  }
}

void read_estimator(const YAML::Node& root, const RobotModel& robot, EstimatorConfig& e) {
  const YAML::Node node = root["estimator"];
  if (!present(node)) return;
  require_map(node, "estimator", "kind, measured, measurement_noise, process_noise, initial_std, ...");
  check_keys(node, "estimator", kEstimatorKeys);
  if (present(node["kind"])) e.kind = to_string(node["kind"], "estimator.kind");
  if (present(node["measured"])) {
    e.measured = to_names(node["measured"], "estimator.measured", "state names (" + join(robot.state_names) + ")");
    check_measured(e.measured, robot);
  }
  const std::vector<std::string> ynames = measured_names(e, robot);
  const auto read = [&](const char* key, std::vector<double>& out, const std::vector<std::string>& names,
                        const char* what) {
    if (present(node[key])) out = to_vector(node[key], std::string("estimator.") + key, names, what);
  };
  read("measurement_noise", e.measurement_noise, ynames, "measured state");
  read("process_noise", e.process_noise, robot.state_names, "state");
  read("initial_std", e.initial_std, robot.state_names, "state");
  read("initial_error", e.initial_error, robot.state_names, "state");
  if (present(node["horizon"])) e.horizon = to_int(node["horizon"], "estimator.horizon");
  if (present(node["gate_probability"])) {
    e.gate_probability = to_double(node["gate_probability"], "estimator.gate_probability");
  }
  const YAML::Node log = node["log"];
  if (present(log)) {
    const std::string path = "estimator.log";
    require_map(log, path, "time, measurement, input: the logged column names");
    check_keys(log, path, kLogKeys);
    if (present(log["time"])) e.log.time = to_string(log["time"], path + ".time");
    if (present(log["measurement"])) {
      e.log.measurement = to_names(log["measurement"], path + ".measurement",
                                   "column names (one per measured state: " + join(ynames) + ")");
    }
    if (present(log["input"])) {
      e.log.input =
          to_names(log["input"], path + ".input", "column names (one per input: " + join(robot.input_names) + ")");
    }
  }
}

void read_simulation(const YAML::Node& root, const RobotModel& robot, SimulationConfig& sim) {
  const YAML::Node node = root["simulation"];
  if (!present(node)) return;
  require_map(node, "simulation", "duration, plant, initial_state, seed, substeps, inner_loop, disturbance");
  check_keys(node, "simulation", kSimulationKeys);
  if (present(node["duration"])) sim.duration = to_double(node["duration"], "simulation.duration");
  if (present(node["plant"])) sim.plant = to_string(node["plant"], "simulation.plant");
  if (present(node["initial_state"])) {
    sim.initial_state = to_vector(node["initial_state"], "simulation.initial_state", robot.state_names, "state");
  }
  if (present(node["seed"])) {
    const long long seed = to_integer(node["seed"], "simulation.seed");
    if (seed < 0 || seed > static_cast<long long>(std::numeric_limits<unsigned>::max())) {
      throw InputError("simulation.seed", "expected an integer from 0 to " +
                                              std::to_string(std::numeric_limits<unsigned>::max()) + ", got " +
                                              describe(node["seed"]));
    }
    sim.seed = static_cast<unsigned>(seed);
  }
  if (present(node["substeps"])) sim.substeps = to_int(node["substeps"], "simulation.substeps");
  if (present(node["inner_loop"])) sim.inner_loop = to_bool(node["inner_loop"], "simulation.inner_loop");
  const YAML::Node dist = node["disturbance"];
  if (present(dist)) {
    const std::string path = "simulation.disturbance";
    require_map(dist, path, "input_offset, input_std, state_std; each optional");
    check_keys(dist, path, kDisturbanceKeys);
    DisturbanceConfig& d = sim.disturbance;
    const auto read = [&](const char* key, std::vector<double>& out, const std::vector<std::string>& names,
                          const char* what) {
      if (present(dist[key])) out = to_vector(dist[key], path + "." + key, names, what);
    };
    read("input_offset", d.input_offset, robot.input_names, "input");
    read("input_std", d.input_std, robot.input_names, "input");
    read("state_std", d.state_std, robot.state_names, "state");
  }
}

Session read_tree(const YAML::Node& root) {
  Session s;
  read_version(root, s);  // first: a newer file may use keys this build does not know
  check_keys(root, "", kTopKeys);
  if (present(root["name"])) s.name = to_string(root["name"], "name");
  if (present(root["description"])) s.description = to_string(root["description"], "description");
  const RobotModel& robot = read_model(root, s);
  read_controller(root, robot, s.controller);
  read_reference(root, robot, s.reference);
  read_estimator(root, robot, s.estimator);
  read_simulation(root, robot, s.simulation);
  return s;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Validation of values (validate_session)
// -----------------------------------------------------------------------------------------

void check_weight(const Eigen::MatrixXd& w, const std::string& path, const std::vector<std::string>& names,
                  const std::string& what) {
  const auto n = static_cast<Eigen::Index>(names.size());
  if (w.rows() != n || w.cols() != n) {
    throw InputError(path, "expected " + weight_hint(names.size(), names, what) + ", got a " +
                               std::to_string(w.rows()) + "x" + std::to_string(w.cols()) + " matrix");
  }
  bool diagonal = true;
  for (Eigen::Index i = 0; diagonal && i < n; ++i) {
    for (Eigen::Index j = 0; diagonal && j < n; ++j) diagonal = i == j || w(i, j) == 0.0;
  }
  if (diagonal) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double v = w(i, i);
      if (!std::isfinite(v) || v < 0.0) {
        throw InputError(index_path(path, static_cast<std::size_t>(i)), "weights must be finite and >= 0, got " +
                                                                            format_number(v) + " (" + what + " " +
                                                                            names[static_cast<std::size_t>(i)] + ")");
      }
    }
    return;
  }
  double scale = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = w(i, j);
      const std::string at = index_path(index_path(path, static_cast<std::size_t>(i)), static_cast<std::size_t>(j));
      if (!std::isfinite(v)) throw InputError(at, "weights must be finite, got " + format_number(v));
      scale = std::max(scale, std::abs(v));
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if (std::abs(w(i, j) - w(j, i)) > 1e-12 * scale) {
        throw InputError(index_path(index_path(path, static_cast<std::size_t>(i)), static_cast<std::size_t>(j)),
                         "the matrix must be symmetric, but [" + std::to_string(i) + "][" + std::to_string(j) +
                             "] = " + format_number(w(i, j)) + " and [" + std::to_string(j) + "][" + std::to_string(i) +
                             "] = " + format_number(w(j, i)) + "; make them equal");
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(w, Eigen::EigenvaluesOnly);
  const double min_eig = eig.eigenvalues().minCoeff();
  if (min_eig < -1e-10 * scale) {
    throw InputError(path, "the matrix must be positive semidefinite, but its smallest eigenvalue is " +
                               format_number(min_eig) + "; raise the diagonal or shrink the off-diagonal entries");
  }
}

void check_vector(const std::vector<double>& v, const std::string& path, const std::vector<std::string>& names,
                  const std::string& what, bool allow_inf) {
  if (v.empty()) return;
  if (v.size() != names.size()) {
    throw InputError(path, "expected " + entries_hint(names.size(), names, what) + ", got " + std::to_string(v.size()));
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::isnan(v[i]) || (!allow_inf && std::isinf(v[i]))) {
      throw InputError(index_path(path, i), std::string("expected a ") +
                                                (allow_inf ? "number or ±.inf" : "finite number") + ", got " +
                                                format_number(v[i]) + " (" + what + " " + names[i] + ")");
    }
  }
}

void check_bounds(const std::vector<double>& lo, const std::vector<double>& hi, const std::string& lo_key,
                  const std::string& hi_key, const std::vector<std::string>& names, const std::string& what) {
  const std::string base = "controller.bounds.";
  check_vector(lo, base + lo_key, names, what, true);
  check_vector(hi, base + hi_key, names, what, true);
  for (std::size_t i = 0; i < lo.size(); ++i) {
    if (lo[i] == kInf) {
      throw InputError(index_path(base + lo_key, i), "a lower bound of .inf leaves no feasible value (" + what + " " +
                                                         names[i] + "); use -.inf for no lower bound");
    }
  }
  for (std::size_t i = 0; i < hi.size(); ++i) {
    if (hi[i] == -kInf) {
      throw InputError(index_path(base + hi_key, i), "an upper bound of -.inf leaves no feasible value (" + what + " " +
                                                         names[i] + "); use .inf for no upper bound");
    }
  }
  if (lo.empty() || hi.empty()) return;
  for (std::size_t i = 0; i < lo.size(); ++i) {
    if (lo[i] > hi[i]) {
      throw InputError(index_path(base + lo_key, i), lo_key + "[" + std::to_string(i) + "] = " + format_number(lo[i]) +
                                                         " is greater than " + hi_key + "[" + std::to_string(i) +
                                                         "] = " + format_number(hi[i]) + " (" + what + " " + names[i] +
                                                         "); swap them or widen the bound");
    }
  }
}

/// SolverConfig::validate() reports "controller.solver.<solver>.<field>: message"; the session
/// key path of a setting is controller.solver.settings.<field>.
InputError solver_error(const std::string& message, const SolverConfig& solver) {
  std::string where = "controller.solver";
  std::string text = message;
  const std::size_t colon = message.find(": ");
  if (colon != std::string::npos) {
    std::string key = message.substr(0, colon);
    text = message.substr(colon + 2);
    const std::string prefix = "controller.solver.";
    if (key.rfind(prefix, 0) == 0) key = key.substr(prefix.size());
    for (const std::string& name : {solver.name, std::string("admm")}) {
      if (key.rfind(name + ".", 0) == 0) {
        key = "settings." + key.substr(name.size() + 1);
        break;
      }
    }
    where = prefix + key;
  }
  return InputError(where, text);
}

void validate_solver(const SolverConfig& solver) {
  const std::vector<std::string> problems = solver.validate();
  if (problems.empty()) {
    const std::vector<std::string> names = solver_names();
    if (std::find(names.begin(), names.end(), solver.name) != names.end()) return;
    throw InputError("controller.solver.name", "unknown solver '" + solver.name + "'; expected one of " + join(names));
  }
  InputError first = solver_error(problems.front(), solver);
  if (problems.size() == 1) throw first;
  std::vector<std::string> rest(problems.begin() + 1, problems.end());
  const std::string prefix = first.where() + ": ";
  throw InputError(first.where(),
                   std::string(first.what()).substr(prefix.size()) + " (also: " + join(rest, "; ") + ")");
}

}  // namespace

void validate_session(const Session& s) {
  if (s.version < 1 || s.version > kSessionVersion) {
    throw InputError("version", "unsupported session version " + std::to_string(s.version) + " (this build reads " +
                                    std::to_string(kSessionVersion) + "); upgrade MPC Studio");
  }
  const ModelRegistry& registry = builtin_models();
  if (s.model.empty()) throw InputError("model.name", "missing; expected one of " + join(registry.names()));
  const RobotModel& robot = registry.get(s.model, "model.name");

  // Parameter overrides: names first (with the list of valid ones), then the model's own checks.
  const std::vector<std::string> pnames = parameter_names(robot);
  ModelParameters params = robot.default_parameters();
  for (const auto& [name, value] : s.parameters) {
    if (std::find(pnames.begin(), pnames.end(), name) == pnames.end()) {
      throw InputError("model.parameters." + name, "unknown parameter; expected one of " + join(pnames));
    }
    if (!std::isfinite(value)) {
      throw InputError("model.parameters." + name, "expected a finite number, got " + format_number(value));
    }
    params.set(name, value);
  }
  if (!s.parameters.empty()) robot.make_plant(params);  // the model's own range checks

  const ControllerConfig& c = s.controller;
  if (!std::isfinite(c.dt) || c.dt <= 0.0) {
    throw InputError("controller.dt", "expected a control period > 0 s, got " + format_number(c.dt));
  }
  if (c.horizon < 1) {
    throw InputError("controller.horizon", "expected an integer >= 1, got " + std::to_string(c.horizon));
  }
  check_weight(c.Q, "controller.Q", robot.state_names, "state");
  check_weight(c.QN, "controller.QN", robot.state_names, "state");
  check_weight(c.R, "controller.R", robot.input_names, "input");
  check_bounds(c.state_min, c.state_max, "state_min", "state_max", robot.state_names, "state");
  check_bounds(c.input_min, c.input_max, "input_min", "input_max", robot.input_names, "input");
  validate_solver(c.solver);

  const ReferenceConfig& r = s.reference;
  if (r.kind.empty()) throw InputError("reference.kind", "missing; expected a reference kind such as constant or sine");
  if (!r.state.empty() &&
      std::find(robot.state_names.begin(), robot.state_names.end(), r.state) == robot.state_names.end()) {
    throw InputError("reference.state", "unknown state '" + r.state + "'; expected one of " + join(robot.state_names));
  }
  check_vector(r.base, "reference.base", robot.state_names, "state", false);
  for (const auto& [key, value] : r.params) {
    if (std::find(kReferenceFixedKeys.begin(), kReferenceFixedKeys.end(), key) != kReferenceFixedKeys.end()) {
      throw InputError("reference." + key, "is a reserved key, not a parameter; rename the parameter");
    }
    if (key.empty()) throw InputError("reference", "a parameter has an empty name");
    if (!std::isfinite(value))
      throw InputError("reference." + key, "expected a finite number, got " + format_number(value));
  }

  for (std::size_t i = 0; i < r.states.size(); ++i) {
    const std::string& name = r.states[i];
    if (std::find(robot.state_names.begin(), robot.state_names.end(), name) == robot.state_names.end()) {
      throw InputError(index_path("reference.states", i),
                       "unknown state '" + name + "'; expected one of " + join(robot.state_names));
    }
    if (std::find(r.states.begin(), r.states.begin() + static_cast<std::ptrdiff_t>(i), name) !=
        r.states.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw InputError(index_path("reference.states", i), "state '" + name + "' is listed twice; list it once");
    }
  }

  const FallbackConfig& fb = c.fallback;
  if (std::find(kFallbackKinds.begin(), kFallbackKinds.end(), fb.kind) == kFallbackKinds.end()) {
    throw InputError("controller.fallback.kind",
                     "unknown fallback '" + fb.kind + "'; expected one of " + join(kFallbackKinds));
  }
  if (fb.gain.size() > 0) {
    const auto nu = static_cast<Eigen::Index>(robot.input_names.size());
    const auto nx = static_cast<Eigen::Index>(robot.state_names.size());
    if (fb.gain.rows() != nu || fb.gain.cols() != nx) {
      throw InputError("controller.fallback.gain", "expected a " + std::to_string(nu) + "x" + std::to_string(nx) +
                                                       " matrix (one row per input), got a " +
                                                       std::to_string(fb.gain.rows()) + "x" +
                                                       std::to_string(fb.gain.cols()) + " matrix");
    }
    for (Eigen::Index i = 0; i < nu; ++i) {
      for (Eigen::Index j = 0; j < nx; ++j) {
        if (!std::isfinite(fb.gain(i, j))) {
          throw InputError(index_path(index_path("controller.fallback.gain", static_cast<std::size_t>(i)),
                                      static_cast<std::size_t>(j)),
                           "expected a finite number, got " + format_number(fb.gain(i, j)));
        }
      }
    }
  }

  const EstimatorConfig& e = s.estimator;
  if (e.kind.empty()) throw InputError("estimator.kind", "missing; expected an estimator kind such as none");
  const std::vector<std::string> kinds = estimator_kinds();
  if (std::find(kinds.begin(), kinds.end(), e.kind) == kinds.end()) {
    throw InputError("estimator.kind", "unknown estimator '" + e.kind + "'; expected one of " + join(kinds));
  }
  check_measured(e.measured, robot);
  const std::vector<std::string> ynames = measured_names(e, robot);
  check_vector(e.measurement_noise, "estimator.measurement_noise", ynames, "measured state", false);
  check_vector(e.process_noise, "estimator.process_noise", robot.state_names, "state", false);
  check_vector(e.initial_std, "estimator.initial_std", robot.state_names, "state", false);
  check_vector(e.initial_error, "estimator.initial_error", robot.state_names, "state", false);
  const auto check_positive = [](const std::vector<double>& v, const std::string& path,
                                 const std::vector<std::string>& names, const char* what, bool allow_zero) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] < 0.0 || (!allow_zero && v[i] == 0.0)) {
        throw InputError(index_path(path, i), std::string("a standard deviation must be ") +
                                                  (allow_zero ? ">= 0" : "> 0") + ", got " + format_number(v[i]) +
                                                  " (" + what + " " + names[i] + ")");
      }
    }
  };
  check_positive(e.measurement_noise, "estimator.measurement_noise", ynames, "measured state", false);
  check_positive(e.process_noise, "estimator.process_noise", robot.state_names, "state", true);
  check_positive(e.initial_std, "estimator.initial_std", robot.state_names, "state", false);
  if (e.horizon < 1) {
    throw InputError("estimator.horizon", "expected an integer >= 1 (the MHE window), got " + std::to_string(e.horizon));
  }
  if (!(e.gate_probability >= 0.0 && e.gate_probability < 1.0)) {
    throw InputError("estimator.gate_probability",
                     "expected a probability in [0, 1) (0 = no gate, e.g. 0.999), got " + format_number(e.gate_probability));
  }
  if (e.log.time.empty()) throw InputError("estimator.log.time", "expected the name of the logged time column");
  if (!e.log.measurement.empty() && e.log.measurement.size() != ynames.size()) {
    throw InputError("estimator.log.measurement", "expected " + entries_hint(ynames.size(), ynames, "measured state") +
                                                      ", got " + std::to_string(e.log.measurement.size()));
  }
  if (!e.log.input.empty() && e.log.input.size() != robot.input_names.size()) {
    throw InputError("estimator.log.input", "expected " +
                                                entries_hint(robot.input_names.size(), robot.input_names, "input") +
                                                ", got " + std::to_string(e.log.input.size()));
  }

  const SimulationConfig& sim = s.simulation;
  if (!std::isfinite(sim.duration) || sim.duration <= 0.0) {
    throw InputError("simulation.duration", "expected a duration > 0 s, got " + format_number(sim.duration));
  }
  if (std::find(kPlants.begin(), kPlants.end(), sim.plant) == kPlants.end()) {
    throw InputError("simulation.plant", "unknown plant '" + sim.plant + "'; expected one of " + join(kPlants));
  }
  check_vector(sim.initial_state, "simulation.initial_state", robot.state_names, "state", false);
  if (sim.substeps < 1) {
    throw InputError("simulation.substeps", "expected an integer >= 1 (RK4 steps per control period), got " +
                                                std::to_string(sim.substeps));
  }
  const DisturbanceConfig& d = sim.disturbance;
  check_vector(d.input_offset, "simulation.disturbance.input_offset", robot.input_names, "input", false);
  check_vector(d.input_std, "simulation.disturbance.input_std", robot.input_names, "input", false);
  check_vector(d.state_std, "simulation.disturbance.state_std", robot.state_names, "state", false);
  check_positive(d.input_std, "simulation.disturbance.input_std", robot.input_names, "input", true);
  check_positive(d.state_std, "simulation.disturbance.state_std", robot.state_names, "state", true);
}

namespace {

// -----------------------------------------------------------------------------------------
// [SECTION] Locating an error in the file
// -----------------------------------------------------------------------------------------

/// The mark of the node a key path ("controller.bounds.state_min[1]") names, or of the deepest
/// node on the way that exists.
YAML::Mark find_mark(const YAML::Node& root, const std::string& path) {
  YAML::Node cur;
  cur.reset(root);
  YAML::Mark best = root.Mark();
  std::size_t pos = 0;
  while (pos < path.size()) {
    std::size_t end = path.find_first_of(".[", pos);
    if (end == std::string::npos) end = path.size();
    const std::string key = path.substr(pos, end - pos);
    if (!key.empty()) {
      if (!cur.IsMap()) return best;
      bool found = false;
      for (auto it = cur.begin(); it != cur.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == key) {
          best = present(it->second) ? it->second.Mark() : it->first.Mark();
          cur.reset(it->second);
          found = true;
          break;
        }
      }
      if (!found) return best;
    }
    pos = end;
    while (pos < path.size() && path[pos] == '[') {
      const std::size_t close = path.find(']', pos);
      if (close == std::string::npos) return best;
      long long index = 0;
      if (!parse_integer(path.substr(pos + 1, close - pos - 1), index) || !cur.IsSequence() || index < 0 ||
          static_cast<std::size_t>(index) >= cur.size()) {
        return best;
      }
      const YAML::Node next = static_cast<const YAML::Node&>(cur)[static_cast<std::size_t>(index)];
      best = next.Mark();
      cur.reset(next);
      pos = close + 1;
    }
    if (pos < path.size() && path[pos] == '.') ++pos;
  }
  return best;
}

std::string location(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null()) return " (in " + source + ")";
  return " (" + source + ", line " + std::to_string(mark.line + 1) + ", column " + std::to_string(mark.column + 1) +
         ")";
}

/// The same error with the file name and position appended to the message.
InputError locate(const InputError& e, const YAML::Node& root, const std::string& source) {
  std::string text = e.what();
  if (!e.where().empty() && text.rfind(e.where() + ": ", 0) == 0) text = text.substr(e.where().size() + 2);
  return InputError(e.where(), text + location(source, find_mark(root, e.where())));
}

// -----------------------------------------------------------------------------------------
// [SECTION] Writing canonical YAML (session_to_yaml)
// -----------------------------------------------------------------------------------------

bool is_reserved_word(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  static const std::set<std::string> words = {"true", "false", "yes", "no", "on", "off", "y", "n", "null", "~"};
  return words.count(s) > 0;
}

/// A text value as a plain scalar when that reads back unchanged, else double-quoted.
std::string format_string(const std::string& s) {
  bool plain =
      !s.empty() && std::isalpha(static_cast<unsigned char>(s.front())) && s.back() != ' ' && !is_reserved_word(s);
  for (std::size_t i = 0; plain && i < s.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(s[i]);
    plain = std::isalnum(ch) || ch == ' ' || ch == '_' || ch == '-' || ch == '.' || ch == ',' || ch == '/' ||
            ch == '(' || ch == ')' || ch == '+' || ch == '=' || ch == ';' || ch == '\'';
  }
  if (plain) return s;
  std::string out = "\"";
  for (const char c : s) {
    const unsigned char ch = static_cast<unsigned char>(c);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (ch < 0x20 || ch == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", ch);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string format_list(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_number(v[i]);
  return out + "]";
}

std::string format_names(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_string(v[i]);
  return out + "]";
}

/// Diagonal weights as one list, anything else as rows.
void write_weight(std::ostringstream& out, const char* key, const Eigen::MatrixXd& w) {
  const bool square = w.rows() == w.cols();
  bool diagonal = square;
  for (Eigen::Index i = 0; diagonal && i < w.rows(); ++i) {
    for (Eigen::Index j = 0; diagonal && j < w.cols(); ++j) diagonal = i == j || w(i, j) == 0.0;
  }
  if (diagonal) {
    std::vector<double> d(static_cast<std::size_t>(w.rows()));
    for (Eigen::Index i = 0; i < w.rows(); ++i) d[static_cast<std::size_t>(i)] = w(i, i);
    out << "  " << key << ": " << format_list(d) << "\n";
    return;
  }
  out << "  " << key << ":\n";
  for (Eigen::Index i = 0; i < w.rows(); ++i) {
    std::vector<double> row(static_cast<std::size_t>(w.cols()));
    for (Eigen::Index j = 0; j < w.cols(); ++j) row[static_cast<std::size_t>(j)] = w(i, j);
    out << "    - " << format_list(row) << "\n";
  }
}

}  // namespace

// -----------------------------------------------------------------------------------------
// [SECTION] Public functions
// -----------------------------------------------------------------------------------------

Session parse_session(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "YAML syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
                                 std::to_string(e.mark.column + 1) + ": " + e.msg + "; fix the file's syntax");
  }
  if (!present(root)) {
    throw InputError(source, "the session is empty; expected at least model: and controller: sections");
  }
  if (!root.IsMap()) {
    throw InputError(source,
                     "expected key: value pairs at the top level (" + join(kTopKeys) + "), got " + describe(root));
  }
  try {
    Session s = read_tree(root);
    validate_session(s);
    return s;
  } catch (const InputError& e) {
    throw locate(e, root, source);
  } catch (const YAML::Exception& e) {
    throw InputError(source, std::string("cannot read the session: ") + e.what());
  }
}

Session load_session(const std::string& path) {
  Session s = parse_session(read_file(path), path);
  s.source_dir = std::filesystem::path(path).parent_path().string();
  return s;
}

std::string session_to_yaml(const Session& s) {
  std::ostringstream out;
  out << "version: " << s.version << "\n";
  if (!s.name.empty()) out << "name: " << format_string(s.name) << "\n";
  if (!s.description.empty()) out << "description: " << format_string(s.description) << "\n";

  out << "model:\n  name: " << format_string(s.model) << "\n";
  if (!s.parameters.empty()) {
    out << "  parameters:\n";
    for (const auto& [name, value] : s.parameters) {
      out << "    " << format_string(name) << ": " << format_number(value) << "\n";
    }
  }

  const ControllerConfig& c = s.controller;
  out << "controller:\n";
  out << "  dt: " << format_number(c.dt) << "\n";
  out << "  horizon: " << c.horizon << "\n";
  write_weight(out, "Q", c.Q);
  write_weight(out, "QN", c.QN);
  write_weight(out, "R", c.R);
  if (!c.state_min.empty() || !c.state_max.empty() || !c.input_min.empty() || !c.input_max.empty()) {
    out << "  bounds:\n";
    const auto bound = [&](const char* key, const std::vector<double>& v) {
      if (!v.empty()) out << "    " << key << ": " << format_list(v) << "\n";
    };
    bound("state_min", c.state_min);
    bound("state_max", c.state_max);
    bound("input_min", c.input_min);
    bound("input_max", c.input_max);
  }
  out << "  solver:\n";
  out << "    name: " << format_string(c.solver.name) << "\n";
  const std::vector<SettingInfo> settings = solver_settings(c.solver);
  if (!settings.empty()) out << "    settings:\n";
  for (const auto& info : settings) {
    out << "      " << info.name << ": ";
    switch (info.type) {
      case SettingType::real: out << format_number(info.value); break;
      case SettingType::integer: out << static_cast<long long>(info.value); break;
      case SettingType::boolean: out << (info.value != 0 ? "true" : "false"); break;
    }
    out << "\n";
  }

  // Keys added after the first session files are written only when they differ from their
  // defaults, so older files stay as they are and the text is still a fixed point.
  if (c.fallback.kind != FallbackConfig{}.kind || c.fallback.gain.size() > 0) {
    out << "  fallback:\n";
    out << "    kind: " << format_string(c.fallback.kind) << "\n";
    if (c.fallback.gain.size() > 0) {
      out << "    gain:\n";
      for (Eigen::Index i = 0; i < c.fallback.gain.rows(); ++i) {
        std::vector<double> row(static_cast<std::size_t>(c.fallback.gain.cols()));
        for (Eigen::Index j = 0; j < c.fallback.gain.cols(); ++j) row[static_cast<std::size_t>(j)] = c.fallback.gain(i, j);
        out << "      - " << format_list(row) << "\n";
      }
    }
  }
  if (c.decoupled) out << "  decoupled: true\n";

  const ReferenceConfig& r = s.reference;
  out << "reference:\n";
  out << "  kind: " << format_string(r.kind) << "\n";
  if (!r.state.empty()) out << "  state: " << format_string(r.state) << "\n";
  if (!r.states.empty()) out << "  states: " << format_names(r.states) << "\n";
  if (!r.file.empty()) out << "  file: " << format_string(r.file) << "\n";
  if (!r.base.empty()) out << "  base: " << format_list(r.base) << "\n";
  for (const auto& [key, value] : r.params) out << "  " << format_string(key) << ": " << format_number(value) << "\n";

  const EstimatorConfig& e = s.estimator;
  const EstimatorConfig e0{};
  out << "estimator:\n  kind: " << format_string(e.kind) << "\n";
  if (!e.measured.empty()) out << "  measured: " << format_names(e.measured) << "\n";
  if (!e.measurement_noise.empty()) out << "  measurement_noise: " << format_list(e.measurement_noise) << "\n";
  if (!e.process_noise.empty()) out << "  process_noise: " << format_list(e.process_noise) << "\n";
  if (!e.initial_std.empty()) out << "  initial_std: " << format_list(e.initial_std) << "\n";
  if (!e.initial_error.empty()) out << "  initial_error: " << format_list(e.initial_error) << "\n";
  if (e.horizon != e0.horizon) out << "  horizon: " << e.horizon << "\n";
  if (e.gate_probability != e0.gate_probability) {
    out << "  gate_probability: " << format_number(e.gate_probability) << "\n";
  }
  if (e.log.time != e0.log.time || !e.log.measurement.empty() || !e.log.input.empty()) {
    out << "  log:\n";
    out << "    time: " << format_string(e.log.time) << "\n";
    if (!e.log.measurement.empty()) out << "    measurement: " << format_names(e.log.measurement) << "\n";
    if (!e.log.input.empty()) out << "    input: " << format_names(e.log.input) << "\n";
  }

  const SimulationConfig& sim = s.simulation;
  out << "simulation:\n";
  out << "  duration: " << format_number(sim.duration) << "\n";
  out << "  plant: " << format_string(sim.plant) << "\n";
  if (!sim.initial_state.empty()) out << "  initial_state: " << format_list(sim.initial_state) << "\n";
  out << "  seed: " << sim.seed << "\n";
  const SimulationConfig sim0{};
  if (sim.substeps != sim0.substeps) out << "  substeps: " << sim.substeps << "\n";
  if (sim.inner_loop != sim0.inner_loop) out << "  inner_loop: " << (sim.inner_loop ? "true" : "false") << "\n";
  const DisturbanceConfig& d = sim.disturbance;
  if (!d.input_offset.empty() || !d.input_std.empty() || !d.state_std.empty()) {
    out << "  disturbance:\n";
    if (!d.input_offset.empty()) out << "    input_offset: " << format_list(d.input_offset) << "\n";
    if (!d.input_std.empty()) out << "    input_std: " << format_list(d.input_std) << "\n";
    if (!d.state_std.empty()) out << "    state_std: " << format_list(d.state_std) << "\n";
  }
  return out.str();
}

void save_session(const Session& s, const std::string& path) { write_file_atomic(path, session_to_yaml(s)); }

}  // namespace mpc
