// The model section of a session: a shipped robot by name, or a model the file writes itself:
// `kind: linear` (matrices inline or from Matrix Market, CSV and .mat files) or
// `kind: nonlinear` (equations). README "Your own robot" has the schema.
#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "mpc/common/error.hpp"
#include "mpc/model/matrix_file.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/model/user_model.hpp"
#include "mpc/models/builtin.hpp"
#include "mpc/session/session.hpp"
#include "session_yaml.hpp"

namespace mpc {

using namespace session_yaml;

namespace {

// -----------------------------------------------------------------------------------------
// [SECTION] Reading
// -----------------------------------------------------------------------------------------

std::string resolve(const std::string& file, const std::string& source_dir) {
  const std::filesystem::path p(file);
  if (p.is_absolute() || source_dir.empty()) return file;
  return (std::filesystem::path(source_dir) / p).string();
}

/// One signal: a name, or {name, unit}.
SignalInfo to_signal(const YAML::Node& node, const std::string& path) {
  if (node.IsScalar()) return {node.Scalar(), ""};
  require_map(node, path, "name and unit, e.g. {name: theta, unit: rad}");
  check_keys(node, path, {"name", "unit"});
  SignalInfo s;
  s.name = to_string(required(node, "name", path, "the signal's name"), child_path(path, "name"));
  if (present(node["unit"])) s.unit = to_string(node["unit"], child_path(path, "unit"));
  return s;
}

std::vector<SignalInfo> named(const std::vector<std::string>& names) {
  std::vector<SignalInfo> out;
  for (const auto& n : names) out.push_back({n, ""});
  return out;
}

std::vector<SignalInfo> to_signals(const YAML::Node& node, const std::string& path) {
  if (!node.IsSequence())
    throw InputError(path, "expected a list of names or {name, unit} entries, got " + describe(node));
  std::vector<SignalInfo> out;
  for (std::size_t i = 0; i < node.size(); ++i) out.push_back(to_signal(node[i], index_path(path, i)));
  return out;
}

/// Numbers of a matrix written as rows (a flat list is one column: a vector such as c).
Eigen::MatrixXd to_rows(const YAML::Node& node, const std::string& path) {
  if (!node.IsSequence()) throw InputError(path, "expected rows of numbers or a file name, got " + describe(node));
  const std::size_t rows = node.size();
  if (rows == 0) throw InputError(path, "expected at least one row, got an empty list");
  bool any_row = false;
  for (std::size_t i = 0; i < rows; ++i) any_row = any_row || node[i].IsSequence();
  if (!any_row) {
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), 1);
    for (std::size_t i = 0; i < rows; ++i) m(static_cast<Eigen::Index>(i), 0) = to_double(node[i], index_path(path, i));
    return m;
  }
  const std::size_t cols = node[0].IsSequence() ? node[0].size() : 0;
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows; ++i) {
    const std::string row_path = index_path(path, i);
    if (!node[i].IsSequence() || node[i].size() != cols) {
      throw InputError(row_path,
                       "expected a row of " + std::to_string(cols) + " numbers like the first row, got " +
                           (node[i].IsSequence() ? std::to_string(node[i].size()) + " numbers" : describe(node[i])));
    }
    for (std::size_t j = 0; j < cols; ++j)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = to_double(node[i][j], index_path(row_path, j));
  }
  return m;
}

/// model.<key>: rows inline, or a file (.mtx, .csv) named relative to the session file.
void read_matrix(const YAML::Node& model, const char* key, const std::string& source_dir, MatrixSource& m) {
  const YAML::Node node = model[key];
  if (!present(node)) return;
  const std::string path = child_path("model", key);
  if (node.IsScalar()) {
    m.origin = MatrixSource::Origin::file;
    m.file = node.Scalar();
    m.value = read_matrix_file(resolve(m.file, source_dir), path);
    return;
  }
  m.origin = MatrixSource::Origin::inline_rows;
  m.value = to_rows(node, path);
}

/// model.file: A, B (C, D, c, Ts) from a MATLAB/Octave .mat file; keys given inline win.
void read_mat_matrices(const YAML::Node& model, const std::string& source_dir, LinearModelSpec& spec) {
  if (!present(model["file"])) return;
  spec.file = to_string(model["file"], "model.file");
  const auto vars = read_mat_file(resolve(spec.file, source_dir), "model.file");
  std::string held;
  for (const auto& [name, value] : vars) held += (held.empty() ? "" : ", ") + name;
  const auto take = [&](const char* name, MatrixSource& m) {
    const auto it = vars.find(name);
    if (m.given() || it == vars.end()) return;
    m.origin = MatrixSource::Origin::mat_file;
    m.file = spec.file;
    m.value = it->second;
  };
  take("A", spec.A);
  take("B", spec.B);
  take("C", spec.C);
  take("D", spec.D);
  take("c", spec.c);
  if (!spec.A.given() || !spec.B.given()) {
    throw InputError("model.file", spec.file + " holds no " + (spec.A.given() ? "B" : "A") +
                                       " (it has: " + (held.empty() ? "no numeric matrices" : held) +
                                       "); save A and B in it (save -v7 file.mat A B C D) or give model.A and model.B");
  }
  // A sample time Ts > 0 (as MATLAB's c2d leaves it) makes the model discrete unless the
  // session says time: continuous; model.dt, when given, wins over Ts.
  const auto ts = vars.find("Ts");
  const bool time_given = present(model["time"]);
  if (ts == vars.end() || ts->second.size() != 1 || !(ts->second(0, 0) > 0)) return;
  if (!time_given) spec.discrete = true;
  if (spec.discrete && spec.dt == 0.0) spec.dt = ts->second(0, 0);
}

OperatingPointSpec read_operating_point(const YAML::Node& model, const std::vector<SignalInfo>& states,
                                        const std::vector<SignalInfo>& inputs, bool trim_allowed) {
  OperatingPointSpec op;
  const YAML::Node node = model["operating_point"];
  if (!present(node)) return op;
  const std::string path = "model.operating_point";
  require_map(node, path, "state and input values, e.g. {state: [0, 0], input: [9.81]}");
  check_keys(node, path, trim_allowed ? kOperatingPointKeys : std::vector<std::string>{"state", "input"});
  read_list(node, "state", path, op.state, signal_names(states), "state");
  read_list(node, "input", path, op.input, signal_names(inputs), "input");
  const YAML::Node trim = node["trim"];
  if (present(trim)) {
    const std::string tpath = path + ".trim";
    require_map(trim, tpath, "inputs to solve for and the states whose derivatives they zero");
    check_keys(trim, tpath, kTrimKeys);
    op.trim_inputs = to_names(required(trim, "inputs", tpath, "the inputs to solve for, e.g. [thrust]"),
                              tpath + ".inputs", "input names");
    if (present(trim["states"])) op.trim_states = to_names(trim["states"], tpath + ".states", "state names");
  }
  return op;
}

std::string read_discretization(const YAML::Node& model) {
  if (!present(model["discretization"])) return "zoh";
  const std::string d = to_string(model["discretization"], "model.discretization");
  for (const auto& k : kDiscretizations)
    if (k == d) return d;
  throw InputError("model.discretization", "unknown method '" + d + "'; expected one of " + join(kDiscretizations));
}

void read_linear(const YAML::Node& model, Session& s) {
  check_keys(model, "model", kLinearModelKeys);
  LinearModelSpec& spec = s.linear_model;
  spec = LinearModelSpec{};
  if (present(model["time"])) {
    const std::string t = to_string(model["time"], "model.time");
    if (t != "continuous" && t != "discrete")
      throw InputError("model.time", "expected continuous or discrete, got '" + t + "'");
    spec.discrete = t == "discrete";
  }
  if (present(model["dt"])) spec.dt = to_double(model["dt"], "model.dt");
  const std::pair<const char*, MatrixSource*> matrices[] = {
      {"A", &spec.A}, {"B", &spec.B}, {"c", &spec.c}, {"C", &spec.C}, {"D", &spec.D}};
  for (const auto& [key, m] : matrices) read_matrix(model, key, s.source_dir, *m);
  read_mat_matrices(model, s.source_dir, spec);
  if (present(model["discretization"])) {
    if (spec.discrete)
      throw InputError("model.discretization",
                       "a discrete-time model is used as it is; remove discretization (or set time: continuous)");
    spec.discretization = read_discretization(model);
  }
  if (present(model["dt"]) && !spec.discrete)
    throw InputError("model.dt", "only discrete-time models have a sample time; remove it or set time: discrete");
  if (present(model["states"])) spec.states = to_signals(model["states"], "model.states");
  if (present(model["inputs"])) spec.inputs = to_signals(model["inputs"], "model.inputs");
  if (present(model["outputs"])) spec.outputs = to_signals(model["outputs"], "model.outputs");
  s.user_model = make_linear_model(spec, s.model);  // sizes and values checked here
  if (present(model["operating_point"])) {          // read against the model's names, checked again
    spec.operating_point =
        read_operating_point(model, named(s.user_model->state_names), named(s.user_model->input_names), false);
    s.user_model = make_linear_model(spec, s.model);
  }
}

void read_parameters(const YAML::Node& model, NonlinearModelSpec& spec) {
  const YAML::Node node = model["parameters"];
  if (!present(node)) return;
  require_map(node, "model.parameters", "name: value pairs, or name: {value, unit, description}");
  check_keys(node, "model.parameters", {});
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = it->first.Scalar(), path = "model.parameters." + name;
    Parameter p;
    p.name = name;
    if (it->second.IsMap()) {
      check_keys(it->second, path, {"value", "unit", "description"});
      p.value = to_double(required(it->second, "value", path, "the parameter's value"), path + ".value");
      if (present(it->second["unit"])) p.unit = to_string(it->second["unit"], path + ".unit");
      if (present(it->second["description"]))
        p.description = to_string(it->second["description"], path + ".description");
    } else {
      p.value = to_double(it->second, path);
    }
    p.source = "session file";
    spec.parameters.push_back(p);
  }
}

void read_equations(const YAML::Node& model, NonlinearModelSpec& spec) {
  const YAML::Node dyn = required(model, "dynamics", "model",
                                  "one equation per state, the state's time derivative: {x: \"v\", v: \"F/m\"}");
  require_map(dyn, "model.dynamics", "state: \"right-hand side\" pairs, one per state");
  const std::vector<std::string> names = signal_names(spec.states);
  check_keys(dyn, "model.dynamics", names);
  for (const std::string& n : names) {
    const YAML::Node e = dyn[n];
    if (!present(e))
      throw InputError("model.dynamics." + n,
                       "missing; give the time derivative of state " + n + ", e.g. " + n + ": \"...\"");
    spec.dynamics.push_back(to_string(e, "model.dynamics." + n));
  }
  const YAML::Node out = model["outputs"];
  if (!present(out)) return;
  if (!out.IsSequence())
    throw InputError("model.outputs", "expected a list of {name, unit, equation} entries, got " + describe(out));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::string path = index_path("model.outputs", i);
    require_map(out[i], path, "name, unit and equation, e.g. {name: voltage, unit: V, equation: \"R*F\"}");
    check_keys(out[i], path, {"name", "unit", "equation"});
    OutputEquation o;
    o.signal.name = to_string(required(out[i], "name", path, "the output's name"), path + ".name");
    if (present(out[i]["unit"])) o.signal.unit = to_string(out[i]["unit"], path + ".unit");
    o.equation = to_string(required(out[i], "equation", path, "the output's equation"), path + ".equation");
    spec.outputs.push_back(o);
  }
}

void read_nonlinear(const YAML::Node& model, Session& s) {
  check_keys(model, "model", kNonlinearModelKeys);
  NonlinearModelSpec& spec = s.nonlinear_model;
  spec = NonlinearModelSpec{};
  spec.states = to_signals(required(model, "states", "model", "the state names, e.g. [x, v]"), "model.states");
  spec.inputs = to_signals(required(model, "inputs", "model", "the input names, e.g. [F]"), "model.inputs");
  read_parameters(model, spec);
  read_equations(model, spec);
  spec.discretization = read_discretization(model);
  spec.operating_point = read_operating_point(model, spec.states, spec.inputs, true);
  s.user_model = make_nonlinear_model(spec, s.model);
}

std::shared_ptr<const RobotModel> read_builtin(const YAML::Node& model, Session& s) {
  check_keys(model, "model", kModelKeys);
  s.model = to_string(required(model, "name", "model",
                               "a robot name, one of " + join(builtin_models().names()) +
                                   " (or kind: linear / kind: nonlinear for a model of your own)"),
                      "model.name");
  const std::shared_ptr<const RobotModel> robot = session_model(s);
  const YAML::Node params = model["parameters"];
  if (present(params)) {
    require_map(params, "model.parameters", "parameter: value pairs");
    check_keys(params, "model.parameters", parameter_names(*robot));
    for (auto it = params.begin(); it != params.end(); ++it) {
      const std::string name = it->first.Scalar();
      s.parameters[name] = to_double(it->second, "model.parameters." + name);
    }
  }
  return robot;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Writing
// -----------------------------------------------------------------------------------------

std::string format_row(const Eigen::MatrixXd& m, Eigen::Index i) {
  std::string out = "[";
  for (Eigen::Index j = 0; j < m.cols(); ++j) out += (j ? ", " : "") + format_number(m(i, j));
  return out + "]";
}

void write_signals(std::ostringstream& out, const char* key, const std::vector<SignalInfo>& signals) {
  if (signals.empty()) return;
  out << "  " << key << ":\n";
  for (const SignalInfo& s : signals) {
    out << "    - {name: " << format_string(s.name);
    if (!s.unit.empty()) out << ", unit: " << format_string(s.unit);
    out << "}\n";
  }
}

void write_matrix(std::ostringstream& out, const char* key, const MatrixSource& m) {
  using Origin = MatrixSource::Origin;
  if (m.origin == Origin::absent || m.origin == Origin::mat_file) return;
  if (m.origin == Origin::file) {
    out << "  " << key << ": " << format_string(m.file) << "\n";
    return;
  }
  if (m.value.cols() == 1 && key[0] == 'c') {  // the affine term as one list
    out << "  " << key << ": " << format_row(m.value.transpose(), 0) << "\n";
    return;
  }
  out << "  " << key << ":\n";
  for (Eigen::Index i = 0; i < m.value.rows(); ++i) out << "    - " << format_row(m.value, i) << "\n";
}

void write_operating_point(std::ostringstream& out, const OperatingPointSpec& op) {
  if (op.state.empty() && op.input.empty() && op.trim_inputs.empty()) return;
  out << "  operating_point:\n";
  if (!op.state.empty()) out << "    state: " << format_list(op.state) << "\n";
  if (!op.input.empty()) out << "    input: " << format_list(op.input) << "\n";
  if (op.trim_inputs.empty()) return;
  out << "    trim:\n      inputs: " << format_names(op.trim_inputs) << "\n";
  if (!op.trim_states.empty()) out << "      states: " << format_names(op.trim_states) << "\n";
}

void write_linear(std::ostringstream& out, const Session& s) {
  const LinearModelSpec& spec = s.linear_model;
  out << "  time: " << (spec.discrete ? "discrete" : "continuous") << "\n";
  if (spec.discrete) {
    out << "  dt: " << format_number(spec.dt) << "\n";
  } else {
    out << "  discretization: " << spec.discretization << "\n";
  }
  if (!spec.file.empty()) out << "  file: " << format_string(spec.file) << "\n";
  write_signals(out, "states", spec.states);
  write_signals(out, "inputs", spec.inputs);
  write_signals(out, "outputs", spec.outputs);
  write_matrix(out, "A", spec.A);
  write_matrix(out, "B", spec.B);
  write_matrix(out, "c", spec.c);
  write_matrix(out, "C", spec.C);
  write_matrix(out, "D", spec.D);
  write_operating_point(out, spec.operating_point);
}

void write_nonlinear(std::ostringstream& out, const Session& s) {
  const NonlinearModelSpec& spec = s.nonlinear_model;
  out << "  discretization: " << spec.discretization << "\n";
  write_signals(out, "states", spec.states);
  write_signals(out, "inputs", spec.inputs);
  if (!spec.parameters.empty()) out << "  parameters:\n";
  for (const Parameter& p : spec.parameters) {
    const auto override_it = s.parameters.find(p.name);
    const double value = override_it != s.parameters.end() ? override_it->second : p.value;
    out << "    " << format_string(p.name) << ": ";
    if (p.unit.empty() && p.description.empty()) {
      out << format_number(value) << "\n";
      continue;
    }
    out << "{value: " << format_number(value);
    if (!p.unit.empty()) out << ", unit: " << format_string(p.unit);
    if (!p.description.empty()) out << ", description: " << format_string(p.description);
    out << "}\n";
  }
  out << "  dynamics:\n";
  for (std::size_t i = 0; i < spec.states.size() && i < spec.dynamics.size(); ++i)
    out << "    " << format_string(spec.states[i].name) << ": " << format_string(spec.dynamics[i]) << "\n";
  if (!spec.outputs.empty()) out << "  outputs:\n";
  for (const OutputEquation& o : spec.outputs) {
    out << "    - {name: " << format_string(o.signal.name);
    if (!o.signal.unit.empty()) out << ", unit: " << format_string(o.signal.unit);
    out << ", equation: " << format_string(o.equation) << "}\n";
  }
  write_operating_point(out, spec.operating_point);
}

}  // namespace

std::shared_ptr<const RobotModel> session_yaml::read_model_section(const YAML::Node& root, Session& s) {
  const YAML::Node model =
      require_map(required(root, "model", "",
                           "model: {name: <robot>} (known robots: " + join(builtin_models().names()) +
                               "), or model: {kind: linear, A: ..., B: ...}, or model: {kind: nonlinear, ...}"),
                  "model", "kind, name and the model's keys");
  s.model_kind = present(model["kind"]) ? to_string(model["kind"], "model.kind") : "builtin";
  if (s.model_kind == "builtin") return read_builtin(model, s);
  if (s.model_kind != "linear" && s.model_kind != "nonlinear")
    throw InputError("model.kind", "unknown kind '" + s.model_kind + "'; expected one of " + join(kModelKinds));
  s.model = present(model["name"]) ? to_string(model["name"], "model.name") : "";
  if (s.model_kind == "linear") {
    read_linear(model, s);
  } else {
    read_nonlinear(model, s);
  }
  return s.user_model;
}

void session_yaml::write_model_section(std::ostringstream& out, const Session& s) {
  out << "model:\n";
  if (s.model_kind == "builtin") {
    out << "  name: " << format_string(s.model) << "\n";
    if (s.parameters.empty()) return;
    out << "  parameters:\n";
    for (const auto& [name, value] : s.parameters)
      out << "    " << format_string(name) << ": " << format_number(value) << "\n";
    return;
  }
  out << "  kind: " << s.model_kind << "\n";
  if (!s.model.empty()) out << "  name: " << format_string(s.model) << "\n";
  if (s.model_kind == "linear") {
    write_linear(out, s);
  } else {
    write_nonlinear(out, s);
  }
}

std::shared_ptr<const RobotModel> session_model(const Session& s) {
  if (s.model_kind == "builtin") {
    if (s.model.empty()) throw InputError("model.name", "missing; expected one of " + join(builtin_models().names()));
    const RobotModel& robot = builtin_models().get(s.model, "model.name");
    return std::shared_ptr<const RobotModel>(std::shared_ptr<const RobotModel>{}, &robot);  // not owned
  }
  if (s.user_model) return s.user_model;
  if (s.model_kind == "linear") return make_linear_model(s.linear_model, s.model);
  if (s.model_kind == "nonlinear") return make_nonlinear_model(s.nonlinear_model, s.model);
  throw InputError("model.kind", "unknown kind '" + s.model_kind + "'; expected one of " + join(kModelKinds));
}

}  // namespace mpc
