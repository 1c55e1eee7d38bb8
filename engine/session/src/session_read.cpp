// Reading session files: the YAML tree read into a Session (types, sizes, unknown keys), and
// errors located in the text (file, line, column).
//
// [SECTION] Sections of the file
// [SECTION] Locating an error in the file
// [SECTION] Public functions
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <set>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/text.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"
#include "mpc/session/session.hpp"
#include "mpc/session/session_keys.hpp"
#include "session_yaml.hpp"

namespace mpc {

using namespace session_yaml;

namespace session_yaml {

bool present(const YAML::Node& node) { return node.IsDefined() && !node.IsNull(); }

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "'" + printable_excerpt(node.Scalar()) + "'";
}

}  // namespace session_yaml

namespace {

// -----------------------------------------------------------------------------------------
// [SECTION] Sections of the file
// -----------------------------------------------------------------------------------------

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
      case SettingType::real:
        value = to_double(v, key);
        break;
      case SettingType::integer:
        value = to_int(v, key);
        break;
      case SettingType::boolean:
        value = to_bool(v, key) ? 1.0 : 0.0;
        break;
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
  const YAML::Node qn = required(node, "QN", "controller", "the terminal state weight: " + q_hint + ", or dare");
  c.QN_dare = qn.IsScalar() && qn.Scalar() == "dare";
  if (!c.QN_dare) c.QN = to_weight(qn, "controller.QN", robot.state_names, "state");
  c.R = to_weight(required(node, "R", "controller", "the input weight: " + r_hint), "controller.R", robot.input_names,
                  "input");
  const YAML::Node bounds = node["bounds"];
  if (present(bounds)) {
    const std::string path = "controller.bounds";
    require_map(bounds, path, "state_min, state_max, input_min, input_max; each optional");
    check_keys(bounds, path, kBoundsKeys);
    read_list(bounds, "state_min", path, c.state_min, robot.state_names, "state");
    read_list(bounds, "state_max", path, c.state_max, robot.state_names, "state");
    read_list(bounds, "input_min", path, c.input_min, robot.input_names, "input");
    read_list(bounds, "input_max", path, c.input_max, robot.input_names, "input");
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

/// The keys of a reference mapping at `path`; `names` are what its state/states/base refer to
/// (the model's states, or its inputs for an input's own reference).
void read_reference_fields(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                           const char* what, ReferenceConfig& r) {
  check_keys(node, path, {});
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    const std::string kpath = path + "." + key;
    if (!present(it->second)) continue;
    if (key == "kind") {
      r.kind = to_string(it->second, kpath);
    } else if (key == "state") {
      r.state = to_string(it->second, kpath);
    } else if (key == "states") {
      r.states = to_names(it->second, kpath, std::string(what) + " names (" + join(names) + ")");
    } else if (key == "file") {
      r.file = to_string(it->second, kpath);
    } else if (key == "base") {
      r.base = to_vector(it->second, kpath, names, what);
    } else if (key == "inputs") {
      continue;  // read_input_references
    } else {
      if (!it->second.IsScalar()) {
        throw InputError(kpath, "expected a number (reference parameters are numbers), got " + describe(it->second));
      }
      r.params[key] = to_double(it->second, kpath);
    }
  }
}

/// reference.inputs: input: value, or input: {kind: ..., parameters} (u_ref of that input).
void read_input_references(const YAML::Node& node, const RobotModel& robot, ReferenceConfig& r) {
  const std::string path = "reference.inputs";
  require_map(node, path, "input: value pairs, or input: {kind: sine, ...}; inputs: " + join(robot.input_names));
  check_keys(node, path, robot.input_names);
  for (auto it = node.begin(); it != node.end(); ++it) {
    InputReference in;
    in.input = it->first.Scalar();
    const std::string ipath = path + "." + in.input;
    if (it->second.IsMap()) {
      in.constant = false;
      if (present(it->second["inputs"])) throw InputError(ipath + ".inputs", "an input's reference has no inputs");
      read_reference_fields(it->second, ipath, robot.input_names, "input", in.signal);
    } else {
      in.value = to_double(it->second, ipath);
    }
    r.inputs.push_back(in);
  }
}

void read_reference(const YAML::Node& root, const RobotModel& robot, ReferenceConfig& r) {
  const YAML::Node node = root["reference"];
  if (!present(node)) return;
  require_map(node, "reference", "kind, state, base, inputs and the kind's parameters");
  read_reference_fields(node, "reference", robot.state_names, "state", r);
  if (present(node["inputs"])) read_input_references(node["inputs"], robot, r);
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
  read_list(node, "measurement_noise", "estimator", e.measurement_noise, ynames, "measured state");
  read_list(node, "process_noise", "estimator", e.process_noise, robot.state_names, "state");
  read_list(node, "initial_std", "estimator", e.initial_std, robot.state_names, "state");
  read_list(node, "initial_error", "estimator", e.initial_error, robot.state_names, "state");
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
    read_list(dist, "input_offset", path, d.input_offset, robot.input_names, "input");
    read_list(dist, "input_std", path, d.input_std, robot.input_names, "input");
    read_list(dist, "state_std", path, d.state_std, robot.state_names, "state");
  }
}

Session read_tree(const YAML::Node& root, const std::string& source_dir) {
  Session s;
  s.source_dir = source_dir;
  read_version(root, s);  // first: a newer file may use keys this build does not know
  check_keys(root, "", kTopKeys);
  if (present(root["name"])) s.name = to_string(root["name"], "name");
  if (present(root["description"])) s.description = to_string(root["description"], "description");
  const std::shared_ptr<const RobotModel> model = read_model_section(root, s);
  const RobotModel& robot = *model;
  read_controller(root, robot, s.controller);
  read_reference(root, robot, s.reference);
  read_estimator(root, robot, s.estimator);
  read_simulation(root, robot, s.simulation);
  return s;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Locating an error in the file
// -----------------------------------------------------------------------------------------

/// The mark of the node a key path ("controller.bounds.state_min[1]") names, or of the deepest
/// node on the way that exists.
YAML::Mark find_mark(const YAML::Node& root, const std::string& path) {
  YAML::Mark best = root.Mark();
  std::vector<KeyStep> steps;
  try {
    steps = parse_key_path(path);
  } catch (const InputError&) {
    return best;
  }
  YAML::Node cur;
  cur.reset(root);
  for (const KeyStep& step : steps) {
    YAML::Node next;
    if (!step.key.empty()) {
      if (!cur.IsMap()) return best;
      bool found = false;
      for (auto it = cur.begin(); it != cur.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == step.key) {
          best = present(it->second) ? it->second.Mark() : it->first.Mark();
          next.reset(it->second);
          found = true;
          break;
        }
      }
      if (!found) return best;
    } else {
      if (!cur.IsSequence() || step.index >= cur.size()) return best;
      next.reset(static_cast<const YAML::Node&>(cur)[step.index]);
      best = next.Mark();
    }
    cur.reset(next);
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

}  // namespace

Session session_yaml::read_session_tree(const YAML::Node& root, const std::string& source_dir) {
  Session s = read_tree(root, source_dir);
  validate_session(s);
  return s;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Public functions
// -----------------------------------------------------------------------------------------

Session parse_session(const std::string& yaml_text, const std::string& source, const std::string& source_dir) {
  const YAML::Node root = load_session_tree(yaml_text, source);
  try {
    return read_session_tree(root, source_dir);
  } catch (const InputError& e) {
    throw locate(e, root, source);
  } catch (const YAML::Exception& e) {
    throw InputError(source, std::string("cannot read the session: ") + e.what());
  }
}

SessionLabel read_session_label(const std::string& yaml_text) {
  SessionLabel label;
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    if (!root.IsMap()) return label;
    const auto text = [](const YAML::Node& n) { return n.IsDefined() && n.IsScalar() ? n.Scalar() : std::string(); };
    label.name = text(root["name"]);
    label.description = text(root["description"]);
    const YAML::Node model = root["model"];
    label.model = model.IsDefined() && model.IsMap() ? text(model["name"]) : text(model);
  } catch (const YAML::Exception&) {
    return SessionLabel{};
  }
  return label;
}

Session load_session(const std::string& path) {
  return parse_session(read_file(path), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace mpc
