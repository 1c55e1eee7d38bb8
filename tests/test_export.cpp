// Exporters: each format is read back (JSON by nlohmann_json, ROS YAML by a checker for its
// flat layout, the C header by compiling and running a C99 program against it) and compared
// exactly with the scenario.
#include <catch2/catch.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/common/version.hpp"
#include "mpc/io/export.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A robot description for names and units only (never instantiated as a plant).
class NamesOnlyRobot : public mpc::RobotModel {
 public:
  mpc::ModelParameters default_parameters() const override { return {}; }
  std::unique_ptr<mpc::Plant> make_plant(const mpc::ModelParameters&) const override { return nullptr; }
};

/// Two states (position, velocity), one input; no robot, so the model name comes from the session.
mpc::Scenario toy_scenario() {
  mpc::Scenario s;
  s.name = "toy_session";
  s.model = "toy";
  mpc::LinearModel& m = s.problem.model;
  m.dt = 0.1;
  m.A.resize(2, 2);
  m.A << 1.0, 0.1, 0.0, 1.0;
  m.B.resize(2, 1);
  m.B << 0.005, 0.1;
  m.c = Eigen::Vector2d(0.0, -0.0981);
  m.state_names = {"p", "v"};
  m.input_names = {"a"};
  s.problem.horizon = 20;
  s.problem.Q = Eigen::Vector2d(10.0, 1.0).asDiagonal();
  s.problem.QN = Eigen::Vector2d(100.0, 10.0).asDiagonal();
  s.problem.R = Eigen::MatrixXd::Constant(1, 1, 0.1);
  s.problem.x_min = Eigen::Vector2d(-kInf, -2.0);
  s.problem.x_max = Eigen::Vector2d(kInf, 2.0);
  s.problem.u_min = Eigen::VectorXd::Constant(1, -1.0);
  s.problem.u_max = Eigen::VectorXd::Constant(1, 1.0);
  s.x0 = Eigen::Vector2d::Zero();
  return s;
}

/// Three states, two inputs, awkward numbers and names that are not C identifiers.
mpc::Scenario odd_scenario(const mpc::RobotModel* robot) {
  mpc::Scenario s;
  s.name = "odd \"session\"";
  s.model = "ignored-when-robot-is-set";
  s.robot = std::shared_ptr<const mpc::RobotModel>(std::shared_ptr<const mpc::RobotModel>{}, robot);  // not owned
  s.solver.admm.rho = 0.3;
  s.solver.admm.max_iter = 1234;
  s.solver.admm.warm_start = false;
  s.solver.admm.adaptive_rho_tolerance = 7.5;
  mpc::LinearModel& m = s.problem.model;
  m.dt = 1.0 / 3.0;
  m.A.resize(3, 3);
  m.A << 1.0 / 3.0, 0.1 + 0.2, -2.5e10,  //
      1e-300, 1.0, 2.0 / 7.0,            //
      -0.0, 123456789.123456789, 5e-324;
  m.B.resize(3, 2);
  m.B << 0.1, -0.7, std::sqrt(2.0), 1e22, 0.0, -1.0 / 9.0;
  m.c = Eigen::Vector3d(0.1, 0.0, -9.81);
  s.problem.horizon = 7;
  Eigen::MatrixXd Q(3, 3);
  Q << 2.0, 0.1, 0.0, 0.1, 3.0, 1.0 / 3.0, 0.0, 1.0 / 3.0, 4.0;
  s.problem.Q = Q;
  s.problem.QN = 10.0 * Q;
  Eigen::MatrixXd R(2, 2);
  R << 0.01, 0.001, 0.001, 0.02;
  s.problem.R = R;
  s.problem.x_min = Eigen::Vector3d(-kInf, -0.5, -kInf);
  s.problem.x_max = Eigen::Vector3d(kInf, 0.5, 1.0 / 3.0);
  s.problem.u_min = Eigen::Vector2d(-kInf, -0.25);
  s.problem.u_max = Eigen::Vector2d(3.5, kInf);
  s.x0 = Eigen::Vector3d::Zero();
  return s;
}

std::unique_ptr<NamesOnlyRobot> odd_robot() {
  auto r = std::make_unique<NamesOnlyRobot>();
  r->name = "odd-bot";
  r->title = "Odd */ robot";
  r->state_names = {"pos x [m]", "\xce\xb8 \"dot\" */", ""};
  r->state_units = {"m", "rad/s", ""};
  r->input_names = {"u-1", "u 1?"};
  r->input_units = {"N", "N\xc2\xb7m"};
  return r;
}

// ------------------------------------------------------------------ JSON checks

void check_json_matrix(const nlohmann::json& j, const Eigen::MatrixXd& m) {
  REQUIRE(j.is_array());
  REQUIRE(j.size() == static_cast<std::size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const auto& row = j[static_cast<std::size_t>(i)];
    REQUIRE(row.size() == static_cast<std::size_t>(m.cols()));
    for (Eigen::Index k = 0; k < m.cols(); ++k) CHECK(row[static_cast<std::size_t>(k)].get<double>() == m(i, k));
  }
}

void check_json_vector(const nlohmann::json& j, const Eigen::VectorXd& v) {
  REQUIRE(j.is_array());
  REQUIRE(j.size() == static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const auto& e = j[static_cast<std::size_t>(i)];
    if (std::isinf(v(i)))
      CHECK(e.is_null());
    else
      CHECK(e.get<double>() == v(i));
  }
}

void check_json(const mpc::Scenario& s, const std::vector<std::string>& state_names,
                const std::vector<std::string>& state_units, const std::string& model) {
  const std::string text = mpc::export_json(s);
  const nlohmann::json j = nlohmann::json::parse(text);
  CHECK(j["mpc_studio_version"] == mpc::kVersion);
  CHECK(j["model"] == model);
  CHECK(j["dt"].get<double>() == s.problem.model.dt);
  CHECK(j["horizon"] == s.problem.horizon);
  CHECK(j["nx"] == s.problem.nx());
  CHECK(j["nu"] == s.problem.nu());
  CHECK(j["state_names"].get<std::vector<std::string>>() == state_names);
  CHECK(j["state_units"].get<std::vector<std::string>>() == state_units);
  CHECK(j["input_names"].size() == static_cast<std::size_t>(s.problem.nu()));
  check_json_matrix(j["A"], s.problem.model.A);
  check_json_matrix(j["B"], s.problem.model.B);
  check_json_vector(j["c"], s.problem.model.c);
  check_json_matrix(j["Q"], s.problem.Q);
  check_json_matrix(j["QN"], s.problem.QN);
  check_json_matrix(j["R"], s.problem.R);
  check_json_vector(j["x_min"], s.problem.x_min);
  check_json_vector(j["x_max"], s.problem.x_max);
  check_json_vector(j["u_min"], s.problem.u_min);
  check_json_vector(j["u_max"], s.problem.u_max);
  const auto& admm = s.solver.admm;
  CHECK(j["solver"]["name"] == "admm");
  CHECK(j["solver"]["settings"]["rho"].get<double>() == admm.rho);
  CHECK(j["solver"]["settings"]["max_iter"] == admm.max_iter);
  CHECK(j["solver"]["settings"]["warm_start"] == admm.warm_start);
  CHECK(j["solver"]["settings"]["adaptive_rho_tolerance"].get<double>() == admm.adaptive_rho_tolerance);
  CHECK(j["note"].get<std::string>().find("null") != std::string::npos);
}

// ------------------------------------------------------------------ ROS YAML checker

/// The flat layout the exporter writes: "<node>:", "  ros__parameters:", then "key: value" at
/// indent 4 and "solver:" children at indent 6 (stored as "solver.<key>").
struct FlatYaml {
  std::vector<std::string> comments;
  std::string node;
  std::map<std::string, std::string> values;
};

FlatYaml parse_flat_yaml(const std::string& text) {
  FlatYaml y;
  std::istringstream in(text);
  std::string line;
  bool in_params = false;
  std::string parent;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      REQUIRE_FALSE(in_params);
      y.comments.push_back(line);
      continue;
    }
    const auto indent = line.find_first_not_of(' ');
    const auto colon = line.find(':', indent);
    REQUIRE(colon != std::string::npos);
    const std::string key = line.substr(indent, colon - indent);
    std::string value = colon + 1 < line.size() ? line.substr(colon + 1) : "";
    if (!value.empty()) {
      REQUIRE(value[0] == ' ');
      value = value.substr(1);
    }
    if (indent == 0) {
      REQUIRE(y.node.empty());
      REQUIRE(value.empty());
      y.node = key;
    } else if (indent == 2) {
      REQUIRE(key == "ros__parameters");
      in_params = true;
    } else if (indent == 4) {
      REQUIRE(in_params);
      if (value.empty()) {
        parent = key;
      } else {
        y.values[key] = value;
        parent.clear();
      }
    } else {
      REQUIRE(indent == 6);
      REQUIRE_FALSE(parent.empty());
      y.values[parent + "." + key] = value;
    }
  }
  return y;
}

/// A real as ROS types it: must carry a decimal point (otherwise it would be an integer).
double yaml_real(const std::string& token) {
  INFO("token '" << token << "'");
  CHECK(token.find('.') != std::string::npos);
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  CHECK(*end == '\0');
  return v;
}

std::vector<double> yaml_reals(const std::string& value) {
  REQUIRE(value.size() >= 2);
  REQUIRE(value.front() == '[');
  REQUIRE(value.back() == ']');
  std::vector<double> out;
  std::istringstream in(value.substr(1, value.size() - 2));
  std::string token;
  while (std::getline(in, token, ',')) {
    const auto b = token.find_first_not_of(' ');
    out.push_back(yaml_real(token.substr(b)));
  }
  return out;
}

/// Double-quoted YAML scalars with the escapes the exporter uses (\" \\ \xNN).
std::vector<std::string> yaml_strings(const std::string& value) {
  std::vector<std::string> out;
  std::size_t i = 0;
  auto next_string = [&]() {
    REQUIRE(value[i] == '"');
    ++i;
    std::string s;
    while (true) {
      REQUIRE(i < value.size());
      const char ch = value[i++];
      if (ch == '"') break;
      if (ch == '\\') {
        const char e = value[i++];
        if (e == 'x') {
          s += static_cast<char>(std::stoi(value.substr(i, 2), nullptr, 16));
          i += 2;
        } else {
          s += e;
        }
      } else {
        s += ch;
      }
    }
    out.push_back(s);
  };
  if (value[0] == '[') {
    ++i;
    while (value[i] != ']') {
      next_string();
      if (value[i] == ',') i += 2;
    }
  } else {
    next_string();
  }
  return out;
}

void check_yaml_matrix(const FlatYaml& y, const std::string& name, const Eigen::MatrixXd& m) {
  INFO("matrix " << name);
  REQUIRE(y.values.count(name + "_rows"));
  CHECK(std::stoi(y.values.at(name + "_rows")) == m.rows());
  CHECK(std::stoi(y.values.at(name + "_cols")) == m.cols());
  const auto v = yaml_reals(y.values.at(name));
  REQUIRE(v.size() == static_cast<std::size_t>(m.size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index k = 0; k < m.cols(); ++k) CHECK(v[static_cast<std::size_t>(i * m.cols() + k)] == m(i, k));
}

void check_yaml_vector(const FlatYaml& y, const std::string& name, const Eigen::VectorXd& e) {
  INFO("vector " << name);
  REQUIRE(y.values.count(name));
  const auto v = yaml_reals(y.values.at(name));
  REQUIRE(v.size() == static_cast<std::size_t>(e.size()));
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    const double want = std::isinf(e(i)) ? std::copysign(mpc::kExportInfinity, e(i)) : e(i);
    CHECK(v[static_cast<std::size_t>(i)] == want);
  }
}

// ------------------------------------------------------------------ C header harness

struct TempDir {
  fs::path path;
  TempDir() {
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path = fs::temp_directory_path() / ("mpcstudio_export_test_" + std::to_string(stamp));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The project's C compiler (CMAKE_C_COMPILER), quoted for the shell. The C header is built
/// with it as a user's firmware build would; a missing compiler fails the tests that need it.
std::string c_compiler() {
  const std::string cc = MPC_C_COMPILER;
  INFO("C compiler: '" << cc << "' (CMAKE_C_COMPILER)");
  REQUIRE(!cc.empty());
  REQUIRE(fs::exists(cc));
  return "'" + cc + "'";
}

/// A C99 program that prints every exported value as "<label> <value>" lines.
std::string c_program(const std::string& p, const std::string& P, const std::string& extra) {
  std::ostringstream c;
  c << "#include <stdio.h>\n#include \"controller.h\"\n#include \"controller.h\"\n"
    << "int main(void) {\n"
    << "  int i, j;\n  double sum = 0.0;\n"
    << "  printf(\"NX %d\\nNU %d\\nN %d\\n\", " << P << "_NX, " << P << "_NU, " << P << "_N);\n"
    << "  printf(\"DT %.17g\\nINF %.17g\\n\", " << P << "_DT, " << P << "_INF);\n"
    << "  printf(\"VERSION %s\\nMODEL %s\\nSOLVER %s\\n\", " << P << "_VERSION, " << P << "_MODEL, " << P
    << "_SOLVER);\n"
    << "  printf(\"RHO %.17g\\nMAX_ITER %d\\nWARM_START %d\\n\", " << P << "_ADMM_RHO, " << P << "_ADMM_MAX_ITER, " << P
    << "_ADMM_WARM_START);\n"
    << "  printf(\"RHO_TOL %.17g\\n\", " << P << "_ADMM_ADAPTIVE_RHO_TOLERANCE);\n";
  auto mat = [&](const std::string& name, const std::string& rows, const std::string& cols) {
    c << "  sum = 0.0;\n"
      << "  for (i = 0; i < " << rows << "; ++i) for (j = 0; j < " << cols << "; ++j) {\n"
      << "    sum += " << p << "_" << name << "[i][j];\n"
      << "    printf(\"" << name << "[%d][%d] %.17g\\n\", i, j, " << p << "_" << name << "[i][j]);\n  }\n"
      << "  printf(\"SUM_" << name << " %.17g\\n\", sum);\n";
  };
  auto vec = [&](const std::string& name, const std::string& size) {
    c << "  for (i = 0; i < " << size << "; ++i) printf(\"" << name << "[%d] %.17g\\n\", i, " << p << "_" << name
      << "[i]);\n";
  };
  mat("A", P + "_NX", P + "_NX");
  mat("B", P + "_NX", P + "_NU");
  vec("c", P + "_NX");
  mat("Q", P + "_NX", P + "_NX");
  mat("QN", P + "_NX", P + "_NX");
  mat("R", P + "_NU", P + "_NU");
  vec("x_min", P + "_NX");
  vec("x_max", P + "_NX");
  vec("u_min", P + "_NU");
  vec("u_max", P + "_NU");
  c << "  for (i = 0; i < " << P << "_NX; ++i) printf(\"STATE[%d] %s|%s\\n\", i, " << p << "_state_names[i], " << p
    << "_state_units[i]);\n"
    << "  for (i = 0; i < " << P << "_NU; ++i) printf(\"INPUT[%d] %s|%s\\n\", i, " << p << "_input_names[i], " << p
    << "_input_units[i]);\n"
    << extra << "  return 0;\n}\n";
  return c.str();
}

/// Compiles header + program with the C compiler (-std=c99 -Wall -Werror -pedantic), runs it
/// and returns its output lines as label -> value.
std::map<std::string, std::string> compile_and_run(const std::string& header, const std::string& program) {
  TempDir dir;
  write_file(dir.path / "controller.h", header);
  write_file(dir.path / "main.c", program);
  const std::string q = "'" + dir.path.string() + "'";
  const std::string compile = c_compiler() + " -std=c99 -Wall -Wextra -Werror -pedantic -o " + q + "/prog " + q +
                              "/main.c > " + q + "/cc.log 2>&1";
  const int rc = std::system(compile.c_str());
  INFO("header:\n" << header);
  INFO("compiler output:\n" << read_file(dir.path / "cc.log"));
  REQUIRE(rc == 0);
  REQUIRE(std::system((q + "/prog > " + q + "/out.txt").c_str()) == 0);
  std::map<std::string, std::string> out;
  std::istringstream in(read_file(dir.path / "out.txt"));
  std::string line;
  while (std::getline(in, line)) {
    const auto sp = line.find(' ');
    REQUIRE(sp != std::string::npos);
    out[line.substr(0, sp)] = line.substr(sp + 1);
  }
  return out;
}

double num(const std::map<std::string, std::string>& out, const std::string& label) {
  INFO("label " << label);
  REQUIRE(out.count(label));
  return std::strtod(out.at(label).c_str(), nullptr);
}

void check_c_matrix(const std::map<std::string, std::string>& out, const std::string& name, const Eigen::MatrixXd& m) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index k = 0; k < m.cols(); ++k) {
      sum += m(i, k);
      CHECK(num(out, name + "[" + std::to_string(i) + "][" + std::to_string(k) + "]") == m(i, k));
    }
  CHECK(num(out, "SUM_" + name) == sum);
}

void check_c_vector(const std::map<std::string, std::string>& out, const std::string& name, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double want = std::isinf(v(i)) ? std::copysign(mpc::kExportInfinity, v(i)) : v(i);
    CHECK(num(out, name + "[" + std::to_string(i) + "]") == want);
  }
}

void check_c_values(const std::map<std::string, std::string>& out, const mpc::Scenario& s) {
  CHECK(num(out, "NX") == s.problem.nx());
  CHECK(num(out, "NU") == s.problem.nu());
  CHECK(num(out, "N") == s.problem.horizon);
  CHECK(num(out, "DT") == s.problem.model.dt);
  CHECK(num(out, "INF") == mpc::kExportInfinity);
  CHECK(out.at("VERSION") == mpc::kVersion);
  CHECK(out.at("SOLVER") == "admm");
  const auto& admm = s.solver.admm;
  CHECK(num(out, "RHO") == admm.rho);
  CHECK(num(out, "MAX_ITER") == admm.max_iter);
  CHECK(num(out, "WARM_START") == (admm.warm_start ? 1 : 0));
  CHECK(num(out, "RHO_TOL") == admm.adaptive_rho_tolerance);
  check_c_matrix(out, "A", s.problem.model.A);
  check_c_matrix(out, "B", s.problem.model.B);
  check_c_vector(out, "c", s.problem.model.c);
  check_c_matrix(out, "Q", s.problem.Q);
  check_c_matrix(out, "QN", s.problem.QN);
  check_c_matrix(out, "R", s.problem.R);
  check_c_vector(out, "x_min", s.problem.x_min);
  check_c_vector(out, "x_max", s.problem.x_max);
  check_c_vector(out, "u_min", s.problem.u_min);
  check_c_vector(out, "u_max", s.problem.u_max);
}

}  // namespace

TEST_CASE("parse_export_format accepts the three names", "[export]") {
  CHECK(mpc::parse_export_format("ros-yaml") == mpc::ExportFormat::ros_yaml);
  CHECK(mpc::parse_export_format("c-header") == mpc::ExportFormat::c_header);
  CHECK(mpc::parse_export_format("json") == mpc::ExportFormat::json);
  for (const auto& name : mpc::export_format_names())
    CHECK(mpc::export_format_name(mpc::parse_export_format(name)) == name);
  CHECK(mpc::export_file_extension(mpc::ExportFormat::c_header) == ".h");
}

TEST_CASE("parse_export_format rejects an unknown name, listing the valid ones", "[export]") {
  for (const std::string bad : {"yaml", "JSON", "", "c_header"}) {
    try {
      mpc::parse_export_format(bad);
      FAIL("no InputError for '" << bad << "'");
    } catch (const mpc::InputError& e) {
      CHECK(e.where() == "--format");
      const std::string what = e.what();
      CHECK(what.find("ros-yaml") != std::string::npos);
      CHECK(what.find("c-header") != std::string::npos);
      CHECK(what.find("json") != std::string::npos);
    }
  }
}

TEST_CASE("JSON export reads back exactly", "[export]") {
  SECTION("toy model without a robot") { check_json(toy_scenario(), {"p", "v"}, {"", ""}, "toy"); }
  SECTION("awkward values, names and units from the robot") {
    const auto robot = odd_robot();
    check_json(odd_scenario(robot.get()), robot->state_names, robot->state_units, "odd-bot");
  }
}

TEST_CASE("ROS YAML export has the ROS 2 layout and reads back exactly", "[export]") {
  const auto robot = odd_robot();
  for (const mpc::Scenario& s : {toy_scenario(), odd_scenario(robot.get())}) {
    const std::string text = mpc::export_ros_yaml(s);
    INFO(text);
    const FlatYaml y = parse_flat_yaml(text);
    CHECK(y.node == "mpc_controller");
    bool inf_note = false;
    for (const auto& c : y.comments) inf_note = inf_note || c.find(".inf") != std::string::npos;
    CHECK(inf_note);
    CHECK(yaml_strings(y.values.at("mpc_studio_version")) == std::vector<std::string>{mpc::kVersion});
    CHECK(yaml_strings(y.values.at("model"))[0] == (s.robot ? s.robot->name : s.model));
    CHECK(yaml_real(y.values.at("dt")) == s.problem.model.dt);
    CHECK(std::stoi(y.values.at("horizon")) == s.problem.horizon);
    CHECK(std::stoi(y.values.at("nx")) == s.problem.nx());
    CHECK(std::stoi(y.values.at("nu")) == s.problem.nu());
    if (s.robot) {
      CHECK(yaml_strings(y.values.at("state_names")) == s.robot->state_names);
      CHECK(yaml_strings(y.values.at("state_units")) == s.robot->state_units);
      CHECK(yaml_strings(y.values.at("input_names")) == s.robot->input_names);
      CHECK(yaml_strings(y.values.at("input_units")) == s.robot->input_units);
    } else {
      CHECK(yaml_strings(y.values.at("state_names")) == s.problem.model.state_names);
      CHECK(yaml_strings(y.values.at("input_names")) == s.problem.model.input_names);
    }
    check_yaml_matrix(y, "A", s.problem.model.A);
    check_yaml_matrix(y, "B", s.problem.model.B);
    check_yaml_vector(y, "c", s.problem.model.c);
    check_yaml_matrix(y, "Q", s.problem.Q);
    check_yaml_matrix(y, "QN", s.problem.QN);
    check_yaml_matrix(y, "R", s.problem.R);
    check_yaml_vector(y, "x_min", s.problem.x_min);
    check_yaml_vector(y, "x_max", s.problem.x_max);
    check_yaml_vector(y, "u_min", s.problem.u_min);
    check_yaml_vector(y, "u_max", s.problem.u_max);
    CHECK(yaml_real(y.values.at("infinity")) == mpc::kExportInfinity);
    const auto& admm = s.solver.admm;
    CHECK(yaml_strings(y.values.at("solver.name"))[0] == "admm");
    CHECK(yaml_real(y.values.at("solver.rho")) == admm.rho);
    CHECK(std::stoi(y.values.at("solver.max_iter")) == admm.max_iter);
    CHECK(y.values.at("solver.warm_start") == (admm.warm_start ? "true" : "false"));
    CHECK(yaml_real(y.values.at("solver.adaptive_rho_tolerance")) == admm.adaptive_rho_tolerance);
  }
}

TEST_CASE("ROS YAML node name is an option", "[export]") {
  mpc::ExportOptions o;
  o.ros_node = "balance node";
  CHECK(parse_flat_yaml(mpc::export_ros_yaml(toy_scenario(), o)).node == "balance_node");
}

TEST_CASE("C header compiles as C99 and holds the scenario's values", "[export]") {
  SECTION("toy model, default prefix") {
    const mpc::Scenario s = toy_scenario();
    const std::string header = mpc::export_c_header(s);
    CHECK(header.find("#ifndef MPC_CONTROLLER_H") != std::string::npos);
    CHECK(header.find("#define MPC_NX 2") != std::string::npos);
    CHECK(header.find("math.h") == std::string::npos);
    const std::string extra = "  printf(\"IDX %d %d %d\\n\", MPC_STATE_P, MPC_STATE_V, MPC_INPUT_A);\n";
    const auto out = compile_and_run(header, c_program("mpc", "MPC", extra));
    check_c_values(out, s);
    CHECK(out.at("MODEL") == "toy");
    CHECK(out.at("IDX") == "0 1 0");
    CHECK(out.at("STATE[0]") == "p|");
    CHECK(out.at("INPUT[0]") == "a|");
  }
  SECTION("awkward values and names, sanitized custom prefix") {
    const auto robot = odd_robot();
    const mpc::Scenario s = odd_scenario(robot.get());
    mpc::ExportOptions o;
    o.c_prefix = "my-robot 2";
    const std::string header = mpc::export_c_header(s, o);
    const std::string extra =
        "  printf(\"IDX %d %d %d %d %d\\n\", MY_ROBOT_2_STATE_POS_X_M, MY_ROBOT_2_STATE_DOT, MY_ROBOT_2_STATE_2,\n"
        "         MY_ROBOT_2_INPUT_U_1, MY_ROBOT_2_INPUT_U_1_1);\n";
    const auto out = compile_and_run(header, c_program("my_robot_2", "MY_ROBOT_2", extra));
    check_c_values(out, s);
    CHECK(out.at("MODEL") == "odd-bot");
    CHECK(out.at("IDX") == "0 1 2 0 1");
    for (std::size_t i = 0; i < robot->state_names.size(); ++i)
      CHECK(out.at("STATE[" + std::to_string(i) + "]") == robot->state_names[i] + "|" + robot->state_units[i]);
    for (std::size_t i = 0; i < robot->input_names.size(); ++i)
      CHECK(out.at("INPUT[" + std::to_string(i) + "]") == robot->input_names[i] + "|" + robot->input_units[i]);
  }
}

TEST_CASE("exports of the Tumbller session read back exactly", "[export]") {
  const mpc::Session session = mpc::load_session(std::string(MPC_SOURCE_DIR) + "/sessions/tumbller_sine.yaml");
  const mpc::Scenario s = mpc::build_scenario(session);
  REQUIRE(s.robot != nullptr);
  check_json(s, s.robot->state_names, s.robot->state_units, "tumbller");
  const FlatYaml y = parse_flat_yaml(mpc::export_ros_yaml(s));
  check_yaml_matrix(y, "A", s.problem.model.A);
  check_yaml_vector(y, "x_min", s.problem.x_min);
  CHECK(yaml_strings(y.values.at("state_units")) == s.robot->state_units);
  const std::string extra = "  printf(\"IDX %d %d\\n\", MPC_STATE_THETA_DOT, MPC_INPUT_F);\n";
  const auto out = compile_and_run(mpc::export_c_header(s), c_program("mpc", "MPC", extra));
  check_c_values(out, s);
  CHECK(out.at("IDX") == "3 0");
  CHECK(out.at("STATE[1]") == "x_dot|m/s");
}

TEST_CASE("export_controller dispatches on the format", "[export]") {
  const mpc::Scenario s = toy_scenario();
  CHECK(mpc::export_controller(s, mpc::ExportFormat::json) == mpc::export_json(s));
  CHECK(mpc::export_controller(s, mpc::ExportFormat::ros_yaml) == mpc::export_ros_yaml(s));
  CHECK(mpc::export_controller(s, mpc::ExportFormat::c_header) == mpc::export_c_header(s));
}

TEST_CASE("JSON export replaces invalid UTF-8 in names", "[export]") {
  mpc::Scenario s = toy_scenario();
  s.problem.model.state_names[0] = "p\xff";
  const auto j = nlohmann::json::parse(mpc::export_json(s));
  CHECK(j["state_names"][0] == "p\xef\xbf\xbd");
}

TEST_CASE("exporters reject inconsistent scenarios naming the field", "[export]") {
  auto where = [](const mpc::Scenario& s) {
    try {
      mpc::export_json(s);
    } catch (const mpc::InputError& e) {
      return e.where();
    }
    return std::string("no error");
  };
  mpc::Scenario s = toy_scenario();
  s.problem.Q = Eigen::MatrixXd::Identity(3, 3);
  CHECK(where(s) == "export.Q");
  s = toy_scenario();
  s.problem.model.A(0, 1) = std::nan("");
  CHECK(where(s) == "export.A");
  s = toy_scenario();
  s.problem.u_max(0) = std::nan("");
  CHECK(where(s) == "export.u_max");
  s = toy_scenario();
  s.problem.horizon = 0;
  CHECK(where(s) == "export.horizon");
  s = toy_scenario();
  s.problem.x_min.resize(0);  // empty bounds are unbounded
  CHECK(where(s) == "no error");
  CHECK(mpc::export_json(s).find("\"x_min\": [\n    null,\n    null\n  ]") != std::string::npos);
}

TEST_CASE("every solver's whole settings table reaches all three formats", "[export]") {
  const auto robot = odd_robot();
  for (const std::string& name : mpc::solver_names()) {
    mpc::Scenario s = odd_scenario(robot.get());
    s.solver.name = name;
    // Move every setting off its default (a boolean flips, a number changes), so a writer that
    // printed defaults instead of the session's values would be caught.
    for (const mpc::SettingInfo& info : mpc::solver_settings(s.solver)) {
      const double changed = info.type == mpc::SettingType::boolean   ? (info.value != 0 ? 0.0 : 1.0)
                             : info.type == mpc::SettingType::integer ? info.value + 3.0
                                                                      : info.value * 1.5 + 0.25;
      mpc::set_solver_setting(s.solver, info.name, changed);
    }
    const auto settings = mpc::solver_settings(s.solver);
    INFO("solver " << name);
    REQUIRE_FALSE(settings.empty());

    const nlohmann::json j = nlohmann::json::parse(mpc::export_json(s));
    CHECK(j["solver"]["name"] == name);
    CHECK(j["solver"]["settings"].size() == settings.size());
    const FlatYaml y = parse_flat_yaml(mpc::export_ros_yaml(s));
    CHECK(yaml_strings(y.values.at("solver.name"))[0] == name);
    std::string macro = name;
    for (char& ch : macro) ch = ch == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    const std::string header = mpc::export_c_header(s);
    for (const mpc::SettingInfo& info : settings) {
      INFO("setting " << info.name);
      const nlohmann::json& v = j["solver"]["settings"][info.name];
      const std::string yv = y.values.at("solver." + info.name);
      std::string upper_name = info.name;
      for (char& ch : upper_name) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      const std::string define = "#define MPC_" + macro + "_" + upper_name + " ";
      const auto at = header.find(define);
      REQUIRE(at != std::string::npos);
      const std::string cv = header.substr(at + define.size(), header.find('\n', at) - at - define.size());
      switch (info.type) {
        case mpc::SettingType::boolean:
          CHECK(v.get<bool>() == (info.value != 0));
          CHECK(yv == (info.value != 0 ? "true" : "false"));
          CHECK(cv == (info.value != 0 ? "1" : "0"));
          break;
        case mpc::SettingType::integer:
          CHECK(v.get<long long>() == static_cast<long long>(info.value));
          CHECK(std::stoll(yv) == static_cast<long long>(info.value));
          CHECK(std::stoll(cv) == static_cast<long long>(info.value));
          break;
        case mpc::SettingType::real:
          CHECK(v.get<double>() == info.value);
          CHECK(yaml_real(yv) == info.value);
          CHECK(std::strtod(cv.c_str(), nullptr) == info.value);
          break;
      }
    }
  }
}
