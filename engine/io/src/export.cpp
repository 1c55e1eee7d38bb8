// Exporters for the tuned controller (DESIGN.md §5 "Exports"): ROS 2 parameter YAML, a plain
// C99 header and JSON. All three are written from one resolved view of the scenario so they
// always agree on names, sizes and values.
#include "mpc/io/export.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/common/version.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Everything an exporter writes, checked and with defaults filled in.
struct ExportData {
  std::string model_name;
  std::string model_title;
  std::string session_name;
  std::string model_kind = "builtin";  ///< builtin | linear | nonlinear (how the model was given)
  std::string discretization = "zoh";  ///< zoh | euler | tustin | foh, or discrete (given in discrete time)
  int nx = 0, nu = 0, horizon = 0;
  double dt = 0.0;
  std::vector<std::string> state_names, state_units, input_names, input_units;
  Eigen::MatrixXd A, B, Q, QN, R;
  Eigen::VectorXd c, x_min, x_max, u_min, u_max;
  Eigen::VectorXd u_op;  ///< the operating input: u_ref wherever the reference sets no input
  std::string solver_name;
  std::vector<SettingInfo> settings;  ///< the solver's settings table, in its fixed order
};

std::string size_text(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

void check_matrix(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols, const std::string& name) {
  if (m.rows() != rows || m.cols() != cols)
    throw InputError("export." + name, "expected " + size_text(rows, cols) + ", got " + size_text(m.rows(), m.cols()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      if (!std::isfinite(m(i, j)))
        throw InputError("export." + name,
                         "entry (" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite");
}

/// Empty means unbounded; otherwise n entries, ±infinity allowed, NaN not.
Eigen::VectorXd resolve_bound(const Eigen::VectorXd& v, int n, double unbounded, const std::string& name) {
  if (v.size() == 0) return Eigen::VectorXd::Constant(n, unbounded);
  if (v.size() != n)
    throw InputError("export." + name, "expected " + std::to_string(n) + " entries, got " + std::to_string(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (std::isnan(v(i))) throw InputError("export." + name, "entry " + std::to_string(i) + " is NaN");
  return v;
}

std::vector<std::string> resolve_names(const std::vector<std::string>* robot_names,
                                       const std::vector<std::string>& model_names, int n, const char* fallback) {
  if (robot_names && static_cast<int>(robot_names->size()) == n) return *robot_names;
  if (static_cast<int>(model_names.size()) == n) return model_names;
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back(std::string(fallback) + std::to_string(i));
  return out;
}

std::vector<std::string> resolve_units(const std::vector<std::string>* robot_units, int n) {
  if (robot_units && static_cast<int>(robot_units->size()) == n) return *robot_units;
  return std::vector<std::string>(static_cast<std::size_t>(n));
}

ExportData resolve(const Scenario& s) {
  const MpcProblem& p = s.problem;
  const LinearModel& m = p.model;
  ExportData d;
  d.model_name = s.robot ? s.robot->name : s.model;
  d.model_title = s.robot ? s.robot->title : std::string();
  d.session_name = s.name;
  d.nx = m.nx();
  d.nu = m.nu();
  if (d.nx < 1) throw InputError("export.A", "the model has no states");
  if (d.nu < 1) throw InputError("export.B", "the model has no inputs");
  d.horizon = p.horizon;
  if (d.horizon < 1) throw InputError("export.horizon", "must be >= 1, got " + std::to_string(d.horizon));
  d.dt = m.dt > 0.0 ? m.dt : s.problem.model.dt;
  if (!(d.dt > 0.0) || !std::isfinite(d.dt)) throw InputError("export.dt", "must be finite and > 0");

  check_matrix(m.A, d.nx, d.nx, "A");
  check_matrix(m.B, d.nx, d.nu, "B");
  d.A = m.A;
  d.B = m.B;
  if (m.c.size() == 0) {
    d.c = Eigen::VectorXd::Zero(d.nx);
  } else {
    check_matrix(m.c, d.nx, 1, "c");
    d.c = m.c;
  }
  check_matrix(p.Q, d.nx, d.nx, "Q");
  check_matrix(p.QN, d.nx, d.nx, "QN");
  check_matrix(p.R, d.nu, d.nu, "R");
  d.Q = p.Q;
  d.QN = p.QN;
  d.R = p.R;
  d.x_min = resolve_bound(p.x_min, d.nx, -kInf, "x_min");
  d.x_max = resolve_bound(p.x_max, d.nx, kInf, "x_max");
  d.u_min = resolve_bound(p.u_min, d.nu, -kInf, "u_min");
  d.u_max = resolve_bound(p.u_max, d.nu, kInf, "u_max");

  const RobotModel* r = s.robot.get();
  if (r) {
    d.model_kind = r->kind;
    d.discretization = r->discretization;
  }
  d.u_op = s.plant ? s.plant->operating_input() : Eigen::VectorXd::Zero(d.nu);
  if (d.u_op.size() != d.nu) throw InputError("export.u_op", "expected one entry per input");
  d.state_names = resolve_names(r ? &r->state_names : nullptr, m.state_names, d.nx, "x");
  d.input_names = resolve_names(r ? &r->input_names : nullptr, m.input_names, d.nu, "u");
  d.state_units = resolve_units(r ? &r->state_units : nullptr, d.nx);
  d.input_units = resolve_units(r ? &r->input_units : nullptr, d.nu);

  const SolverConfig& solver = s.solver;
  d.solver_name = solver.name;
  d.settings = solver_settings(solver);
  return d;
}

/// Shortest decimal text that reads back to exactly v (at most 17 significant digits),
/// always with a decimal point in the mantissa ("1.0", "1.0e+20") so every YAML and C reader
/// types it as a real.
std::string real_text(double v) {
  std::array<char, 64> buf{};
  auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string t(buf.data(), res.ptr);
  const auto e = t.find_first_of("eE");
  const std::string mantissa = t.substr(0, e);
  if (mantissa.find('.') == std::string::npos) {
    if (e == std::string::npos)
      t += ".0";
    else
      t.insert(e, ".0");
  }
  return t;
}

/// A setting's value as YAML / C text: integers without a decimal point, booleans by name
/// (YAML) or 0/1 (C).
std::string setting_text(const SettingInfo& info, bool c_syntax) {
  switch (info.type) {
    case SettingType::integer:
      return std::to_string(static_cast<long long>(info.value));
    case SettingType::boolean:
      return c_syntax ? (info.value != 0 ? "1" : "0") : (info.value != 0 ? "true" : "false");
    case SettingType::real:
      break;
  }
  return real_text(info.value);
}

/// A bound for the YAML and C outputs: infinities become ±kExportInfinity (C: ±<PREFIX>_INF).
std::string bound_text(double v, const std::string& inf_name) {
  if (std::isinf(v)) return (v < 0 ? "-" : "") + inf_name;
  return real_text(v);
}

/// Text safe inside a one-line comment: control characters become spaces.
std::string one_line(const std::string& s) {
  std::string out;
  for (char ch : s) out += (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) ? ' ' : ch;
  return out;
}

/// "Model given as: nonlinear equations, linearized and discretized by zoh".
std::string model_origin(const ExportData& d) {
  std::string given = d.model_kind == "linear"      ? "linear matrices"
                      : d.model_kind == "nonlinear" ? "nonlinear equations, linearized at the operating point"
                                                    : "built-in model, linearized at the operating point";
  if (d.discretization == "discrete") return "Model given as: " + given + " in discrete time (used as given).";
  return "Model given as: " + given + "; discretized by " + d.discretization + ".";
}

std::string units_text(const std::string& unit) { return unit.empty() ? "-" : unit; }

// ---------------------------------------------------------------------------------- YAML

std::string yaml_string(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7f) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", static_cast<unsigned>(u));
      out += esc;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string yaml_string_list(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + yaml_string(v[i]);
  return out + "]";
}

std::string yaml_node_name(const std::string& name) {
  if (name == "/**") return "\"/**\"";
  std::string out;
  for (char ch : name) {
    const bool ok =
        (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '/';
    out += ok ? ch : '_';
  }
  return out.empty() ? "mpc_controller" : out;
}

void yaml_matrix(std::ostringstream& o, const std::string& ind, const std::string& name, const Eigen::MatrixXd& m) {
  o << ind << name << "_rows: " << m.rows() << "\n";
  o << ind << name << "_cols: " << m.cols() << "\n";
  o << ind << name << ": [";
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) o << ((i || j) ? ", " : "") << real_text(m(i, j));
  o << "]\n";
}

void yaml_vector(std::ostringstream& o, const std::string& ind, const std::string& name, const Eigen::VectorXd& v,
                 bool bound) {
  o << ind << name << ": [";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    o << (i ? ", " : "") << (bound ? bound_text(v(i), real_text(kExportInfinity)) : real_text(v(i)));
  o << "]\n";
}

// ---------------------------------------------------------------------------------- C

bool ident_char(char ch) {
  return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_';
}

std::string c_prefix(const std::string& requested) {
  std::string out;
  for (char ch : requested) out += ident_char(ch) ? ch : '_';
  // Empty, a leading digit or a leading underscore (reserved before a capital in the macros)
  // would not give valid, portable identifiers.
  if (out.empty()) return "mpc";
  if (out[0] == '_' || (out[0] >= '0' && out[0] <= '9')) out = "mpc" + std::string(out[0] == '_' ? "" : "_") + out;
  return out;
}

std::string upper(std::string s) {
  for (char& ch : s)
    if (ch >= 'a' && ch <= 'z') ch = static_cast<char>(ch - 'a' + 'A');
  return s;
}

/// Upper-case identifier tail for a state or input name: runs of other characters become one
/// '_'; empty (or already used) names fall back to the index.
std::vector<std::string> c_name_tails(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  std::set<std::string> used;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::string t;
    for (char ch : names[i]) {
      if (ident_char(ch))
        t += ch;
      else if (!t.empty() && t.back() != '_')
        t += '_';
    }
    while (!t.empty() && t.back() == '_') t.pop_back();
    t = upper(t);
    if (t.empty() || used.count(t)) t = (t.empty() ? "" : t + "_") + std::to_string(i);
    while (used.count(t)) t += "_";
    used.insert(t);
    out.push_back(t);
  }
  return out;
}

/// C string literal; non-ASCII bytes as three-digit octal escapes so the header is plain ASCII.
std::string c_string(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u >= 0x7f || ch == '?') {
      // '?' escaped too so no trigraph can form.
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\%03o", static_cast<unsigned>(u));
      out += esc;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

/// Text safe inside a /* */ comment on one line.
std::string c_comment(const std::string& s) {
  std::string out = one_line(s);
  std::string::size_type pos = 0;
  while ((pos = out.find("*/", pos)) != std::string::npos) out.replace(pos, 2, "* /");
  return out;
}

void c_matrix(std::ostringstream& o, const std::string& ident, const std::string& rows, const std::string& cols,
              const Eigen::MatrixXd& m) {
  o << "static const double " << ident << "[" << rows << "][" << cols << "] = {\n";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    o << "  {";
    for (Eigen::Index j = 0; j < m.cols(); ++j) o << (j ? ", " : "") << real_text(m(i, j));
    o << "}" << (i + 1 < m.rows() ? "," : "") << "\n";
  }
  o << "};\n";
}

void c_vector(std::ostringstream& o, const std::string& ident, const std::string& size, const Eigen::VectorXd& v,
              const std::string& inf_name) {
  o << "static const double " << ident << "[" << size << "] = {";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    o << (i ? ", " : "") << (inf_name.empty() ? real_text(v(i)) : bound_text(v(i), inf_name));
  o << "};\n";
}

void c_strings(std::ostringstream& o, const std::string& ident, const std::string& size,
               const std::vector<std::string>& v) {
  o << "static const char *const " << ident << "[" << size << "] = {";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << c_string(v[i]);
  o << "};\n";
}

}  // namespace

ExportFormat parse_export_format(const std::string& name) {
  if (name == "ros-yaml") return ExportFormat::ros_yaml;
  if (name == "c-header") return ExportFormat::c_header;
  if (name == "json") return ExportFormat::json;
  throw InputError("--format", "unknown export format '" + name + "'; valid: ros-yaml, c-header, json");
}

std::vector<std::string> export_format_names() { return {"ros-yaml", "c-header", "json"}; }

std::string export_format_name(ExportFormat f) {
  switch (f) {
    case ExportFormat::ros_yaml:
      return "ros-yaml";
    case ExportFormat::c_header:
      return "c-header";
    case ExportFormat::json:
      return "json";
  }
  return "json";
}

std::string export_file_extension(ExportFormat f) {
  switch (f) {
    case ExportFormat::ros_yaml:
      return ".yaml";
    case ExportFormat::c_header:
      return ".h";
    case ExportFormat::json:
      return ".json";
  }
  return ".json";
}

std::string export_ros_yaml(const Scenario& s, const ExportOptions& options) {
  const ExportData d = resolve(s);
  std::ostringstream o;
  o << "# MPC Studio " << kVersion << " controller export (ROS 2 parameter file)\n";
  o << "# Model: " << one_line(d.model_name);
  if (!d.model_title.empty()) o << " (" << one_line(d.model_title) << ")";
  o << "\n";
  if (!d.session_name.empty()) o << "# Session: " << one_line(d.session_name) << "\n";
  o << "# " << model_origin(d) << "\n";
  o << "# Discrete model x[k+1] = A x[k] + B u[k] + c, sample time dt [s], horizon N steps; u_op is the\n";
  o << "# operating input (the input reference u_ref where the reference sets none).\n";
  o << "# Matrices are flat row-major lists with <name>_rows and <name>_cols (ROS parameters have no\n";
  o << "# nested lists). Infinite bounds are written as +/-" << real_text(kExportInfinity)
    << " because ROS YAML parsers disagree\n";
  o << "# about .inf: treat any bound with magnitude >= " << real_text(kExportInfinity) << " as unbounded.\n";
  o << yaml_node_name(options.ros_node) << ":\n";
  o << "  ros__parameters:\n";
  const std::string ind = "    ";
  o << ind << "mpc_studio_version: " << yaml_string(kVersion) << "\n";
  o << ind << "model: " << yaml_string(d.model_name) << "\n";
  o << ind << "model_title: " << yaml_string(d.model_title) << "\n";
  o << ind << "model_kind: " << yaml_string(d.model_kind) << "\n";
  o << ind << "discretization: " << yaml_string(d.discretization) << "\n";
  o << ind << "session: " << yaml_string(d.session_name) << "\n";
  o << ind << "dt: " << real_text(d.dt) << "\n";
  o << ind << "horizon: " << d.horizon << "\n";
  o << ind << "nx: " << d.nx << "\n";
  o << ind << "nu: " << d.nu << "\n";
  o << ind << "state_names: " << yaml_string_list(d.state_names) << "\n";
  o << ind << "state_units: " << yaml_string_list(d.state_units) << "\n";
  o << ind << "input_names: " << yaml_string_list(d.input_names) << "\n";
  o << ind << "input_units: " << yaml_string_list(d.input_units) << "\n";
  yaml_matrix(o, ind, "A", d.A);
  yaml_matrix(o, ind, "B", d.B);
  yaml_vector(o, ind, "c", d.c, false);
  yaml_matrix(o, ind, "Q", d.Q);
  yaml_matrix(o, ind, "QN", d.QN);
  yaml_matrix(o, ind, "R", d.R);
  o << ind << "infinity: " << real_text(kExportInfinity) << "\n";
  yaml_vector(o, ind, "x_min", d.x_min, true);
  yaml_vector(o, ind, "x_max", d.x_max, true);
  yaml_vector(o, ind, "u_min", d.u_min, true);
  yaml_vector(o, ind, "u_max", d.u_max, true);
  yaml_vector(o, ind, "u_op", d.u_op, false);
  o << ind << "solver:\n";
  const std::string ind2 = ind + "  ";
  o << ind2 << "name: " << yaml_string(d.solver_name) << "\n";
  for (const SettingInfo& info : d.settings) o << ind2 << info.name << ": " << setting_text(info, false) << "\n";
  return o.str();
}

std::string export_c_header(const Scenario& s, const ExportOptions& options) {
  const ExportData d = resolve(s);
  const std::string p = c_prefix(options.c_prefix);
  const std::string P = upper(p);
  const std::string NX = P + "_NX", NU = P + "_NU", INF = P + "_INF";
  const std::string guard = P + "_CONTROLLER_H";
  std::ostringstream o;
  o << "/*\n";
  o << " * MPC Studio " << kVersion << " controller export (plain C99, no dependencies).\n";
  o << " * Model: " << c_comment(d.model_name);
  if (!d.model_title.empty()) o << " (" << c_comment(d.model_title) << ")";
  o << "\n";
  if (!d.session_name.empty()) o << " * Session: " << c_comment(d.session_name) << "\n";
  o << " * " << c_comment(model_origin(d)) << "\n";
  o << " * Discrete model x[k+1] = A x[k] + B u[k] + c, sample time " << P << "_DT [s], horizon " << P << "_N steps;\n";
  o << " * " << p << "_u_op is the operating input (u_ref where the reference sets none).\n";
  o << " * Arrays are row-major; infinite bounds are +/-" << INF << ".\n";
  o << " *\n * States:\n";
  for (int i = 0; i < d.nx; ++i)
    o << " *   " << i << "  " << c_comment(d.state_names[static_cast<std::size_t>(i)]) << " ["
      << c_comment(units_text(d.state_units[static_cast<std::size_t>(i)])) << "]\n";
  o << " * Inputs:\n";
  for (int i = 0; i < d.nu; ++i)
    o << " *   " << i << "  " << c_comment(d.input_names[static_cast<std::size_t>(i)]) << " ["
      << c_comment(units_text(d.input_units[static_cast<std::size_t>(i)])) << "]\n";
  o << " * Solver: " << c_comment(d.solver_name) << "\n";
  o << " */\n";
  o << "#ifndef " << guard << "\n#define " << guard << "\n\n";
  o << "#define " << P << "_VERSION " << c_string(kVersion) << "\n";
  o << "#define " << P << "_MODEL " << c_string(d.model_name) << "\n";
  o << "#define " << P << "_MODEL_KIND " << c_string(d.model_kind) << "\n";
  o << "#define " << P << "_DISCRETIZATION " << c_string(d.discretization) << "\n";
  o << "#define " << NX << " " << d.nx << "\n";
  o << "#define " << NU << " " << d.nu << "\n";
  o << "#define " << P << "_N " << d.horizon << "\n";
  o << "#define " << P << "_DT " << real_text(d.dt) << "\n";
  o << "#define " << INF << " " << real_text(kExportInfinity) << "\n\n";

  o << "/* State and input indices. */\n";
  const auto state_tails = c_name_tails(d.state_names);
  const auto input_tails = c_name_tails(d.input_names);
  for (std::size_t i = 0; i < state_tails.size(); ++i)
    o << "#define " << P << "_STATE_" << state_tails[i] << " " << i << "\n";
  for (std::size_t i = 0; i < input_tails.size(); ++i)
    o << "#define " << P << "_INPUT_" << input_tails[i] << " " << i << "\n";
  o << "\n";

  o << "/* Solver settings. */\n";
  o << "#define " << P << "_SOLVER " << c_string(d.solver_name) << "\n";
  // <PREFIX>_<SOLVER>_<SETTING>, e.g. MPC_ADMM_RHO, MPC_ACTIVE_SET_MAX_ITER.
  std::string solver_macro = upper(d.solver_name);
  for (char& ch : solver_macro)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  for (const SettingInfo& info : d.settings)
    o << "#define " << P << "_" << solver_macro << "_" << upper(info.name) << " " << setting_text(info, true) << "\n";
  o << "\n";

  c_strings(o, p + "_state_names", NX, d.state_names);
  c_strings(o, p + "_state_units", NX, d.state_units);
  c_strings(o, p + "_input_names", NU, d.input_names);
  c_strings(o, p + "_input_units", NU, d.input_units);
  o << "\n";
  c_matrix(o, p + "_A", NX, NX, d.A);
  c_matrix(o, p + "_B", NX, NU, d.B);
  c_vector(o, p + "_c", NX, d.c, "");
  c_matrix(o, p + "_Q", NX, NX, d.Q);
  c_matrix(o, p + "_QN", NX, NX, d.QN);
  c_matrix(o, p + "_R", NU, NU, d.R);
  c_vector(o, p + "_x_min", NX, d.x_min, INF);
  c_vector(o, p + "_x_max", NX, d.x_max, INF);
  c_vector(o, p + "_u_min", NU, d.u_min, INF);
  c_vector(o, p + "_u_max", NU, d.u_max, INF);
  c_vector(o, p + "_u_op", NU, d.u_op, "");
  o << "\n#endif /* " << guard << " */\n";
  return o.str();
}

std::string export_json(const Scenario& s, const ExportOptions& options) {
  (void)options;
  const ExportData d = resolve(s);
  using Json = nlohmann::ordered_json;
  auto matrix = [](const Eigen::MatrixXd& m) {
    Json rows = Json::array();
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      Json row = Json::array();
      for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
      rows.push_back(std::move(row));
    }
    return rows;
  };
  auto vector = [](const Eigen::VectorXd& v) {
    Json a = Json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (std::isinf(v(i)))
        a.push_back(nullptr);
      else
        a.push_back(v(i));
    }
    return a;
  };
  Json j;
  j["format"] = "mpcstudio-controller";
  j["format_version"] = 1;
  j["mpc_studio_version"] = kVersion;
  j["model"] = d.model_name;
  j["model_title"] = d.model_title;
  j["model_kind"] = d.model_kind;
  j["discretization"] = d.discretization;
  j["session"] = d.session_name;
  j["note"] =
      "Discrete model x[k+1] = A x[k] + B u[k] + c with sample time dt [s] and horizon N steps. "
      "Matrices are arrays of rows. A null bound is unbounded (-infinity in x_min/u_min, +infinity in "
      "x_max/u_max).";
  j["dt"] = d.dt;
  j["horizon"] = d.horizon;
  j["nx"] = d.nx;
  j["nu"] = d.nu;
  j["state_names"] = d.state_names;
  j["state_units"] = d.state_units;
  j["input_names"] = d.input_names;
  j["input_units"] = d.input_units;
  j["A"] = matrix(d.A);
  j["B"] = matrix(d.B);
  j["c"] = vector(d.c);
  j["Q"] = matrix(d.Q);
  j["QN"] = matrix(d.QN);
  j["R"] = matrix(d.R);
  j["x_min"] = vector(d.x_min);
  j["x_max"] = vector(d.x_max);
  j["u_min"] = vector(d.u_min);
  j["u_max"] = vector(d.u_max);
  j["u_op"] = vector(d.u_op);
  Json solver;
  solver["name"] = d.solver_name;
  Json settings = Json::object();
  for (const SettingInfo& info : d.settings) {
    switch (info.type) {
      case SettingType::real:
        settings[info.name] = info.value;
        break;
      case SettingType::integer:
        settings[info.name] = static_cast<long long>(info.value);
        break;
      case SettingType::boolean:
        settings[info.name] = info.value != 0;
        break;
    }
  }
  solver["settings"] = std::move(settings);
  j["solver"] = std::move(solver);
  // Names that are not valid UTF-8 get U+FFFD rather than an exception from the writer.
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

std::string export_controller(const Scenario& s, ExportFormat f, const ExportOptions& options) {
  switch (f) {
    case ExportFormat::ros_yaml:
      return export_ros_yaml(s, options);
    case ExportFormat::c_header:
      return export_c_header(s, options);
    case ExportFormat::json:
      return export_json(s, options);
  }
  throw InputError("--format", "unknown export format");
}

}  // namespace mpc
