// Session files: parsing, validation messages (key path, expectation, position), round trip.
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/session.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;

namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A fresh folder under the system temp directory, removed with everything in it.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() /
           ("mpcstudio-session-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

// Line numbers matter: tests check the reported position (Q is on line 9, R on line 11).
const std::string kBase = R"(version: 1
name: Tumbller sine tracking
description: inline test session
model:
  name: tumbller
controller:
  dt: 0.01
  horizon: 20
  Q: [1000, 0.1, 3, 0.1]
  QN: [10000, 1, 30, 1]
  R: [0.1]
  bounds:
    state_min: [-.inf, -1, -1.5708, -.inf]
    state_max: [.inf, 1, 1.5708, .inf]
    input_min: [-1]
    input_max: [1]
  solver:
    name: admm
    settings: {rho: 0.1, eps_abs: 1e-4, max_iter: 4000, warm_start: true}
reference:
  kind: sine
  state: x
  amplitude: 0.3
  omega: 0.8
estimator:
  kind: none
simulation:
  duration: 10
  plant: linear
  initial_state: [0, 0, 0, 0]
  seed: 1
)";

/// kBase with the one occurrence of `from` replaced by `to`.
std::string edit(const std::string& from, const std::string& to) {
  const std::size_t at = kBase.find(from);
  REQUIRE(at != std::string::npos);
  REQUIRE(kBase.find(from, at + 1) == std::string::npos);
  std::string out = kBase;
  out.replace(at, from.size(), to);
  return out;
}

/// Parsing `yaml` throws an InputError with this where() and a message containing `fragment`.
void check_error(const std::string& yaml, const std::string& where, const std::string& fragment) {
  INFO(yaml);
  try {
    parse_session(yaml, "test.yaml");
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(e.where() == where);
    CHECK_THAT(e.what(), Contains(fragment));
    return;
  }
  FAIL("expected an InputError at " << where);
}

void check_equal(const Session& a, const Session& b) {
  CHECK(a.version == b.version);
  CHECK(a.name == b.name);
  CHECK(a.description == b.description);
  CHECK(a.model == b.model);
  CHECK(a.parameters == b.parameters);
  const ControllerConfig& ca = a.controller;
  const ControllerConfig& cb = b.controller;
  CHECK(ca.dt == cb.dt);
  CHECK(ca.horizon == cb.horizon);
  for (const auto& [x, y] : {std::pair{&ca.Q, &cb.Q}, std::pair{&ca.QN, &cb.QN}, std::pair{&ca.R, &cb.R}}) {
    REQUIRE(x->rows() == y->rows());
    REQUIRE(x->cols() == y->cols());
    CHECK(*x == *y);
  }
  CHECK(ca.state_min == cb.state_min);
  CHECK(ca.state_max == cb.state_max);
  CHECK(ca.input_min == cb.input_min);
  CHECK(ca.input_max == cb.input_max);
  CHECK(ca.solver.name == cb.solver.name);
  const AdmmSettings& sa = ca.solver.admm;
  const AdmmSettings& sb = cb.solver.admm;
  CHECK(sa.rho == sb.rho);
  CHECK(sa.sigma == sb.sigma);
  CHECK(sa.alpha == sb.alpha);
  CHECK(sa.eps_abs == sb.eps_abs);
  CHECK(sa.eps_rel == sb.eps_rel);
  CHECK(sa.eps_prim_inf == sb.eps_prim_inf);
  CHECK(sa.eps_dual_inf == sb.eps_dual_inf);
  CHECK(sa.max_iter == sb.max_iter);
  CHECK(sa.check_interval == sb.check_interval);
  CHECK(sa.time_limit == sb.time_limit);
  CHECK(sa.warm_start == sb.warm_start);
  CHECK(sa.adaptive_rho == sb.adaptive_rho);
  CHECK(sa.scaling_iterations == sb.scaling_iterations);
  CHECK(sa.adaptive_rho_interval == sb.adaptive_rho_interval);
  CHECK(sa.adaptive_rho_tolerance == sb.adaptive_rho_tolerance);
  CHECK(a.reference.kind == b.reference.kind);
  CHECK(a.reference.state == b.reference.state);
  CHECK(a.reference.params == b.reference.params);
  CHECK(a.reference.base == b.reference.base);
  CHECK(a.estimator.kind == b.estimator.kind);
  CHECK(a.simulation.duration == b.simulation.duration);
  CHECK(a.simulation.plant == b.simulation.plant);
  CHECK(a.simulation.initial_state == b.simulation.initial_state);
  CHECK(a.simulation.seed == b.simulation.seed);
}

}  // namespace

// [SECTION] Reading good files

TEST_CASE("the shipped Tumbller session parses", "[session]") {
  const std::string path = std::string(MPC_SOURCE_DIR) + "/sessions/tumbller_sine.yaml";
  if (!fs::exists(path)) {
    WARN("sessions/tumbller_sine.yaml is not there yet");
    return;
  }
  const Session s = load_session(path);
  CHECK(s.version == 1);
  CHECK(s.model == "tumbller");
  CHECK(s.controller.dt == 0.01);
  CHECK(s.controller.horizon == 20);
  CHECK(s.controller.Q == Eigen::Vector4d(1000, 0.1, 3, 0.1).asDiagonal().toDenseMatrix());
  CHECK(s.controller.QN == Eigen::Vector4d(10000, 1, 30, 1).asDiagonal().toDenseMatrix());
  CHECK(s.controller.R.rows() == 1);
  CHECK(s.controller.R(0, 0) == 0.1);
  REQUIRE(s.controller.state_min.size() == 4);
  CHECK(s.controller.state_min[0] == -kInf);
  CHECK(s.controller.state_max[3] == kInf);
  CHECK(s.controller.state_max[2] == Approx(M_PI / 2));
  CHECK(s.controller.solver.name == "admm");
  CHECK(s.controller.solver.admm.eps_abs > 0);
  CHECK(s.reference.kind == "sine");
  CHECK(s.reference.state == "x");
  CHECK(s.reference.params.at("amplitude") == 0.3);
  CHECK(s.simulation.plant == "linear");

  check_equal(parse_session(session_to_yaml(s)), s);

  // The same session as the code-built fixture the engine tests use (the file adds a description).
  Session fixture = test::tumbller_sine_session();
  fixture.description = s.description;
  check_equal(s, fixture);
}

TEST_CASE("an inline session parses with defaults for what it leaves out", "[session]") {
  const Session s = parse_session(kBase, "test.yaml");
  CHECK(s.name == "Tumbller sine tracking");
  CHECK(s.controller.Q.rows() == 4);
  CHECK(s.controller.Q(2, 2) == 3);
  CHECK(s.controller.Q(0, 1) == 0);
  CHECK(s.controller.solver.admm.max_iter == 4000);
  CHECK(s.controller.solver.admm.sigma == AdmmSettings{}.sigma);
  CHECK(s.simulation.seed == 1);

  const Session minimal = parse_session(R"(
model: {name: tumbller}
controller: {dt: 0.02, horizon: 10, Q: [1, 1, 1, 1], QN: [1, 1, 1, 1], R: [1]}
)");
  CHECK(minimal.version == kSessionVersion);
  CHECK(minimal.controller.state_min.empty());
  CHECK(minimal.controller.input_max.empty());
  CHECK(minimal.controller.solver.name == "admm");
  CHECK(minimal.reference.kind == ReferenceConfig{}.kind);
  CHECK(minimal.estimator.kind == "none");
  CHECK(minimal.simulation.duration == SimulationConfig{}.duration);
  CHECK(minimal.simulation.initial_state.empty());
}

TEST_CASE("full weight matrices are read as rows", "[session]") {
  const Session s = parse_session(edit("Q: [1000, 0.1, 3, 0.1]",
                                       "Q:\n    - [2, 1, 0, 0]\n    - [1, 2, 0, 0]\n    - [0, 0, 3, 0]\n"
                                       "    - [0, 0, 0, 4]"));
  CHECK(s.controller.Q(0, 1) == 1);
  CHECK(s.controller.Q(1, 0) == 1);
  CHECK(s.controller.Q(3, 3) == 4);
}

TEST_CASE("yaml-cpp 0.7 reads .inf, -.inf and .nan as IEEE values; sessions accept them only where allowed",
          "[session]") {
  // How the library converts (the session reader accepts the same spellings).
  const YAML::Node n = YAML::Load("[.inf, -.inf, .nan, .Inf, +.inf, -.INF, .NaN, inf]");
  CHECK(n[0].as<double>() == kInf);
  CHECK(n[1].as<double>() == -kInf);
  CHECK(std::isnan(n[2].as<double>()));
  CHECK(n[3].as<double>() == kInf);
  CHECK(n[4].as<double>() == kInf);
  CHECK(n[5].as<double>() == -kInf);
  CHECK(std::isnan(n[6].as<double>()));
  CHECK_THROWS_AS(n[7].as<double>(), YAML::BadConversion);  // "inf" is not a YAML float

  const Session s =
      parse_session(edit("state_min: [-.inf, -1, -1.5708, -.inf]", "state_min: [-.INF, -1, -1.5708, -.Inf]"));
  CHECK(s.controller.state_min[0] == -kInf);
  CHECK(s.controller.state_min[3] == -kInf);
  check_error(edit("state_max: [.inf, 1, 1.5708, .inf]", "state_max: [.inf, 1, .nan, .inf]"),
              "controller.bounds.state_max[2]", "got .nan");
  check_error(edit("state_max: [.inf, 1, 1.5708, .inf]", "state_max: [inf, 1, 1.5708, .inf]"),
              "controller.bounds.state_max[0]", "expected a number, got 'inf'");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [.inf, 0.1, 3, 0.1]"), "controller.Q[0]",
              "weights must be finite and >= 0, got .inf");
  check_error(edit("initial_state: [0, 0, 0, 0]", "initial_state: [0, .inf, 0, 0]"), "simulation.initial_state[1]",
              "finite");
}

// [SECTION] One test per kind of bad input

TEST_CASE("unknown keys name the path and the keys expected there", "[session]") {
  check_error(edit("  Q: [1000", "  Qx: [1000"), "controller.Qx",
              "controller.Qx: unknown key; expected one of dt, horizon, Q, QN, R, bounds, solver");
  check_error(edit("description:", "descripton:"), "descripton", "unknown key; expected one of version, name");
  check_error(edit("  name: tumbller", "  name: tumbller\n  params: {}"), "model.params",
              "expected one of kind, name, parameters");
  check_error(edit("    input_max: [1]", "    input_max: [1]\n    rate_max: [1]"), "controller.bounds.rate_max",
              "expected one of state_min, state_max, input_min, input_max");
  check_error(edit("rho: 0.1", "rhoo: 0.1"), "controller.solver.settings.rhoo", "expected one of rho, sigma");
  check_error(edit("  seed: 1", "  seed: 1\n  noise: 0.1"), "simulation.noise",
              "expected one of duration, plant, initial_state, seed");
  check_error(edit("  kind: none", "  kind: none\n  gain: 1"), "estimator.gain", "expected one of kind");
}

TEST_CASE("duplicate keys are refused", "[session]") {
  check_error(edit("  horizon: 20", "  horizon: 20\n  horizon: 30"), "controller.horizon", "duplicate key");
}

TEST_CASE("missing required keys are named", "[session]") {
  check_error(edit("  name: tumbller\n", "  parameters: {}\n"), "model.name",
              "missing; expected a robot name, one of ");
  check_error(edit("  name: tumbller\n", "  parameters: {}\n"), "model.name", "tumbller");
  check_error(edit("  dt: 0.01\n", ""), "controller.dt", "missing; expected the control period");
  check_error(edit("  horizon: 20\n", ""), "controller.horizon", "missing");
  check_error(edit("  Q: [1000, 0.1, 3, 0.1]\n", ""), "controller.Q", "missing; expected the state weight");
  check_error(edit("  QN: [10000, 1, 30, 1]\n", ""), "controller.QN", "missing; expected the terminal state weight");
  check_error(edit("  R: [0.1]\n", ""), "controller.R", "missing; expected the input weight");
  check_error("controller: {dt: 0.01}\n", "model", "missing");
  check_error("model: {name: tumbller}\n", "controller", "missing");
}

TEST_CASE("weight sizes are checked against the model", "[session]") {
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [1000, 0.1, 3]"), "controller.Q",
              "controller.Q: expected 4 entries (one per state: x, x_dot, theta, theta_dot) or a 4x4 matrix, got 3");
  check_error(edit("QN: [10000, 1, 30, 1]", "QN: [10000, 1, 30, 1, 5]"), "controller.QN", "got 5");
  check_error(edit("R: [0.1]", "R: [0.1, 0.1]"), "controller.R",
              "expected 1 entries (one per input: F) or a 1x1 matrix, got 2");
  check_error(edit("R: [0.1]", "R: []"), "controller.R", "got 0");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]"), "controller.Q",
              "got a matrix with 3 rows");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 0, 0, 0], [0, 1, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
              "controller.Q[1]", "expected 4 entries in each row");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 0, 0, 0], 1, 1, 1]"), "controller.Q", "mixes numbers and rows");
  check_error(edit("input_min: [-1]", "input_min: [-1, -2]"), "controller.bounds.input_min",
              "expected 1 entries (one per input: F), got 2");
  check_error(edit("initial_state: [0, 0, 0, 0]", "initial_state: [0, 0]"), "simulation.initial_state", "got 2");
  check_error(edit("  state: x\n", "  state: x\n  base: [0, 0, 0]\n"), "reference.base", "got 3");

  // validate_session catches the same for sessions built in code.
  Session s = test::tumbller_sine_session();
  s.controller.Q = Eigen::MatrixXd::Identity(3, 3);
  try {
    validate_session(s);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == "controller.Q");
    CHECK_THAT(e.what(), Contains("got a 3x3 matrix"));
  }
}

TEST_CASE("negative or NaN weights are refused", "[session]") {
  check_error(edit("R: [0.1]", "R: [-0.1]"), "controller.R[0]",
              "controller.R[0]: weights must be finite and >= 0, got -0.1");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [1000, .nan, 3, 0.1]"), "controller.Q[1]", "got .nan (state x_dot)");
  check_error(edit("QN: [10000, 1, 30, 1]", "QN: [10000, 1, -30, 1]"), "controller.QN[2]", "got -30");
  // A zero R passes this check (weights >= 0) but leaves the QP not strictly convex in the
  // inputs, which is refused too (tests/test_limits.cpp).
  check_error(edit("R: [0.1]", "R: [0]"), "controller.R", "controller.R: is zero");
}

TEST_CASE("full weight matrices must be symmetric and positive semidefinite", "[session]") {
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
              "controller.Q[0][1]", "must be symmetric");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 2, 0, 0], [2, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
              "controller.Q", "positive semidefinite, but its smallest eigenvalue is -");
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, .nan, 0], [0, 0, 0, 1]]"),
              "controller.Q[2]", "finite");
  // Singular but PSD is fine.
  CHECK_NOTHROW(
      parse_session(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [[1, 1, 0, 0], [1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]")));
}

TEST_CASE("the horizon must be an integer >= 1", "[session]") {
  check_error(edit("horizon: 20", "horizon: 0"), "controller.horizon", "expected an integer >= 1, got 0");
  check_error(edit("horizon: 20", "horizon: -3"), "controller.horizon", ">= 1");
  check_error(edit("horizon: 20", "horizon: 20.5"), "controller.horizon", "expected an integer, got '20.5'");
  check_error(edit("horizon: 20", "horizon: twenty"), "controller.horizon",
              "controller.horizon: expected an integer, got 'twenty'");
  check_error(edit("horizon: 20", "horizon: 99999999999"), "controller.horizon", "out of range");
}

TEST_CASE("dt must be > 0", "[session]") {
  check_error(edit("dt: 0.01", "dt: 0"), "controller.dt", "expected a control period > 0 s, got 0");
  check_error(edit("dt: 0.01", "dt: -0.01"), "controller.dt", "got -0.01");
  check_error(edit("dt: 0.01", "dt: .inf"), "controller.dt", "> 0");
}

TEST_CASE("a lower bound above its upper bound is refused", "[session]") {
  check_error(edit("state_min: [-.inf, -1,", "state_min: [-.inf, 2,"), "controller.bounds.state_min[1]",
              "state_min[1] = 2 is greater than state_max[1] = 1 (state x_dot); swap them or widen the bound");
  check_error(edit("input_min: [-1]", "input_min: [3]"), "controller.bounds.input_min[0]", "greater than input_max");
  check_error(edit("input_min: [-1]", "input_min: [.inf]"), "controller.bounds.input_min[0]",
              "use -.inf for no lower bound");
  check_error(edit("input_max: [1]", "input_max: [-.inf]"), "controller.bounds.input_max[0]",
              "use .inf for no upper bound");
  // One side alone is fine; equal bounds are fine.
  CHECK_NOTHROW(parse_session(edit("    input_max: [1]\n", "")));
  CHECK_NOTHROW(parse_session(edit("input_min: [-1]", "input_min: [1]")));
}

TEST_CASE("an unknown model is refused with the registry's list", "[session]") {
  check_error(edit("name: tumbller", "name: segway"), "model.name", "unknown model 'segway'");
  check_error(edit("name: tumbller", "name: segway"), "model.name", "tumbller");
}

TEST_CASE("model parameter overrides are checked", "[session]") {
  const Session s = parse_session(edit("  name: tumbller", "  name: tumbller\n  parameters: {cart_mass: 0.5}"));
  CHECK(s.parameters.at("cart_mass") == 0.5);
  check_error(edit("  name: tumbller", "  name: tumbller\n  parameters: {cart_mas: 0.5}"), "model.parameters.cart_mas",
              "unknown key; expected one of cart_mass, pendulum_mass");
  check_error(edit("  name: tumbller", "  name: tumbller\n  parameters: {cart_mass: heavy}"),
              "model.parameters.cart_mass", "expected a number, got 'heavy'");
  check_error(edit("  name: tumbller", "  name: tumbller\n  parameters: {cart_mass: .nan}"),
              "model.parameters.cart_mass", "finite");
  check_error(edit("  name: tumbller", "  name: tumbller\n  parameters: [1]"), "model.parameters",
              "expected a mapping");

  // Sessions built in code go through the same names check.
  Session bad = test::tumbller_sine_session();
  bad.parameters["mass"] = 1.0;
  CHECK_THROWS_WITH(validate_session(bad), Contains("model.parameters.mass: unknown parameter"));
}

TEST_CASE("solver names and settings are checked by the solver's own validation", "[session]") {
  check_error(edit("name: admm", "name: osqp"), "controller.solver.name", "unknown solver 'osqp'");
  check_error(edit("rho: 0.1", "rho: -1"), "controller.solver.settings.rho", "must be > 0");
  check_error(edit("rho: 0.1", "rho: 0.1, alpha: 2.5"), "controller.solver.settings.alpha", "(0, 2)");
  check_error(edit("max_iter: 4000", "max_iter: 0"), "controller.solver.settings.max_iter", ">= 1");
  check_error(edit("max_iter: 4000", "max_iter: 1e3"), "controller.solver.settings.max_iter",
              "expected an integer, got '1e3'");
  check_error(edit("warm_start: true", "warm_start: maybe"), "controller.solver.settings.warm_start",
              "expected true or false, got 'maybe'");
  const Session s = parse_session(edit("warm_start: true",
                                       "warm_start: false, check_interval: 5, sigma: 1e-5, adaptive_rho: no, "
                                       "scaling_iterations: 0, adaptive_rho_interval: 50, adaptive_rho_tolerance: 3"));
  CHECK_FALSE(s.controller.solver.admm.adaptive_rho);
  CHECK(s.controller.solver.admm.scaling_iterations == 0);
  CHECK(s.controller.solver.admm.adaptive_rho_interval == 50);
  CHECK(s.controller.solver.admm.adaptive_rho_tolerance == 3);
  CHECK_FALSE(s.controller.solver.admm.warm_start);
  CHECK(s.controller.solver.admm.check_interval == 5);
  CHECK(s.controller.solver.admm.sigma == 1e-5);
}

TEST_CASE("sessions carry every setting of every solver", "[session]") {
  // Each setting of each solver's table is changed, written and read back.
  for (const std::string& name : solver_names()) {
    INFO("solver " << name);
    Session s = test::tumbller_sine_session();
    s.controller.solver.name = name;
    const auto defaults = solver_settings(s.controller.solver);
    REQUIRE(!defaults.empty());
    for (const auto& info : defaults) {
      const double changed = info.type == SettingType::boolean   ? (info.value != 0 ? 0.0 : 1.0)
                             : info.type == SettingType::integer ? info.value + 3
                                                                 : (info.value != 0 ? info.value * 0.9 : 0.25);
      set_solver_setting(s.controller.solver, info.name, changed);
    }
    const Session back = parse_session(session_to_yaml(s), "roundtrip.yaml");
    const auto want = solver_settings(s.controller.solver);
    const auto got = solver_settings(back.controller.solver);
    REQUIRE(got.size() == want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      INFO("setting " << want[i].name);
      CHECK(got[i].value == want[i].value);
      CHECK(got[i].value != defaults[i].value);
    }
  }
}

TEST_CASE("a setting of another solver is refused", "[session][bad-input]") {
  std::string text = read_file(test::source_path("sessions/tumbller_sine.yaml"));
  const auto pos = text.find("eps_abs");
  REQUIRE(pos != std::string::npos);
  text.replace(pos, 7, "hot_start");  // an active-set setting under admm
  try {
    parse_session(text, "x.yaml");
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == "controller.solver.settings.hot_start");
    CHECK_THAT(std::string(e.what()), Catch::Contains("eps_abs"));
  }
}

TEST_CASE("YAML syntax errors report line and column", "[session]") {
  const std::string text = "version: 1\nmodel:\n  name: tumbller\ncontroller: [dt: 0.01\n";
  try {
    parse_session(text, "broken.yaml");
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == "broken.yaml");
    CHECK_THAT(e.what(), Contains("YAML syntax error at line"));
    CHECK_THAT(e.what(), Contains("column"));
  }
  check_error(edit("  dt: 0.01", "  dt: 0.01\n dt2: 1"), "test.yaml", "YAML syntax error at line 8");
  check_error("", "test.yaml", "the session is empty");
  check_error("- 1\n- 2\n", "test.yaml", "expected key: value pairs at the top level");
}

TEST_CASE("wrong types say what was expected and what was found", "[session]") {
  check_error(edit("dt: 0.01", "dt: fast"), "controller.dt", "controller.dt: expected a number, got 'fast'");
  check_error(edit("R: [0.1]", "R: 0.1"), "controller.R",
              "expected 1 entries (one per input: F) or a 1x1 matrix, got '0.1'");
  check_error(edit("R: [0.1]", "R: [abc]"), "controller.R[0]", "expected a number, got 'abc'");
  check_error(edit("  name: tumbller", "  name: [tumbller]"), "model.name", "expected a text value, got a list");
  check_error(
      "model: {name: tumbller}\ncontroller: {dt: 0.01, horizon: 5, Q: [1, 1, 1, 1], QN: [1, 1, 1, 1], "
      "R: [1], bounds: [1, 2]}\n",
      "controller.bounds", "expected a mapping");
  check_error(edit("  seed: 1", "  seed: -1"), "simulation.seed", "expected an integer from 0 to");
  check_error(edit("  amplitude: 0.3", "  amplitude: [0.3]"), "reference.amplitude", "expected a number");
  check_error(edit("  plant: linear", "  plant: rk45"), "simulation.plant", "expected one of linear, nonlinear");
  check_error(edit("  state: x\n", "  state: y\n"), "reference.state", "unknown state 'y'; expected one of x, x_dot");
  check_error(edit("  duration: 10", "  duration: 0"), "simulation.duration", "> 0");
}

TEST_CASE("a newer session version is refused before anything else", "[session]") {
  check_error(edit("version: 1", "version: 2"), "version",
              "version: unsupported session version 2 (this build reads 1); upgrade MPC Studio");
  // A newer file may use keys this build does not know: the version is the message, not the key.
  check_error(edit("version: 1", "version: 2\nplugins: {}"), "version", "unsupported session version 2");
  check_error(edit("version: 1", "version: 0"), "version", "expected a positive integer");
  check_error(edit("version: 1", "version: one"), "version", "expected an integer, got 'one'");
}

TEST_CASE("messages carry the file name and position; load_session names the path", "[session]") {
  check_error(edit("Q: [1000, 0.1, 3, 0.1]", "Q: [1000, 0.1, 3]"), "controller.Q", "(test.yaml, line 9, column 6)");
  check_error(edit("R: [0.1]", "R: [-0.1]"), "controller.R[0]", "(test.yaml, line 11, column 7)");
  check_error(edit("  dt: 0.01\n", ""), "controller.dt", "(test.yaml, line ");

  TempDir dir;
  const std::string path = dir.file("bad.yaml");
  write_file_atomic(path, edit("horizon: 20", "horizon: twenty"));
  try {
    load_session(path);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == "controller.horizon");
    CHECK_THAT(e.what(), Contains("got 'twenty' (" + path + ", line 8, column 12)"));
  }
  const std::string missing = dir.file("missing.yaml");
  try {
    load_session(missing);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == missing);
    CHECK_THAT(e.what(), Contains("cannot open: No such file or directory"));
  }
}

TEST_CASE("every file in tests/data/bad_sessions is refused at the key it names", "[session]") {
  const fs::path folder = fs::path(MPC_SOURCE_DIR) / "tests" / "data" / "bad_sessions";
  REQUIRE(fs::is_directory(folder));
  int files = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    const std::string text = read_file(entry.path().string());
    // First line: "# expect: <where> | <part of the message>"
    const std::string tag = "# expect: ";
    REQUIRE(text.rfind(tag, 0) == 0);
    const std::string line = text.substr(tag.size(), text.find('\n') - tag.size());
    const std::size_t bar = line.find(" | ");
    REQUIRE(bar != std::string::npos);
    std::string where = line.substr(0, bar);
    if (where == "<file>") where = entry.path().string();
    const std::string fragment = line.substr(bar + 3);
    INFO(entry.path().string());
    try {
      load_session(entry.path().string());
      FAIL("expected an InputError");
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(e.where() == where);
      CHECK_THAT(e.what(), Contains(fragment));
      CHECK_THAT(e.what(), Contains(entry.path().string()));
    }
  }
  CHECK(files >= 3);
}

// [SECTION] Writing

TEST_CASE("session_to_yaml round-trips field by field", "[session]") {
  SECTION("the inline session") {
    const Session s = parse_session(kBase);
    const std::string yaml = session_to_yaml(s);
    INFO(yaml);
    check_equal(parse_session(yaml), s);
    CHECK_THAT(yaml, Contains("  Q: [1000, 0.1, 3, 0.1]\n"));
    CHECK_THAT(yaml, Contains("state_min: [-.inf, -1, -1.5708, -.inf]"));
    CHECK_THAT(yaml, Contains("state_max: [.inf, 1, 1.5708, .inf]"));
    CHECK(session_to_yaml(parse_session(yaml)) == yaml);  // canonical: a fixed point
  }
  SECTION("a session built in code, with everything set") {
    Session s = test::tumbller_sine_session();
    s.name = "yes";  // a YAML boolean word: must be quoted to stay a text
    s.description = "line one: \"quoted\" # not a comment\n\tline two \\ backslash, ünïcode";
    s.parameters = {{"cart_mass", 0.5}, {"friction", 0.0125}};
    Eigen::Matrix4d q;
    q << 2, 0.5, 0, 0, 0.5, 2, 0, 0, 0, 0, 1.0 / 3.0, 0, 0, 0, 0, 1e-9;
    s.controller.Q = q;
    s.controller.dt = 0.1 + 0.2;  // not a short decimal
    s.controller.state_min.clear();
    s.controller.input_max.clear();
    s.controller.solver.admm.rho = 0.123456789012345;
    s.controller.solver.admm.warm_start = false;
    s.controller.solver.admm.time_limit = 1.7976931348623157e308;  // double's largest (no limit in practice)
    s.controller.solver.admm.max_iter = 123;
    s.controller.solver.admm.adaptive_rho = false;
    s.controller.solver.admm.scaling_iterations = 3;
    s.controller.solver.admm.adaptive_rho_interval = 7;
    s.controller.solver.admm.adaptive_rho_tolerance = 2.5;
    s.reference.base = {0.1, 0, -0.2, 0};
    s.reference.params["phase"] = -M_PI;
    // Numbers at the edges of the plain/scientific switch and of double's range (reference
    // values are held to |value| <= 1e15, so the upper switch at 1e16 is a weight's).
    s.reference.params["tiny"] = 5e-324;
    s.reference.params["edge_low"] = 1e-5;
    s.reference.params["below_edge"] = 9.999999999999999e-6;
    s.reference.params["largest_value"] = 1e15;
    s.controller.QN(0, 0) = 1e16;
    s.reference.params["fraction"] = 123456.789;
    s.simulation.plant = "nonlinear";
    s.simulation.seed = 4000000000u;
    s.simulation.duration = 2.5;
    const std::string yaml = session_to_yaml(s);
    INFO(yaml);
    const Session back = parse_session(yaml);
    check_equal(back, s);
    CHECK_THAT(yaml, Contains("    - [2, 0.5, 0, 0]\n"));
    CHECK_THAT(yaml, Contains("name: \"yes\""));
    CHECK(session_to_yaml(back) == yaml);
  }
}

TEST_CASE("save_session writes a file load_session reads back", "[session]") {
  TempDir dir;
  const std::string path = dir.file("s.yaml");
  const Session s = test::tumbller_sine_session();
  save_session(s, path);
  check_equal(load_session(path), s);
  save_session(s, path);  // overwriting is fine
  CHECK(fs::exists(path));
  CHECK_THROWS_AS(save_session(s, dir.file("no/such/dir/s.yaml")), InputError);
}

TEST_CASE("validate_session accepts the code-built fixture", "[session]") {
  CHECK_NOTHROW(validate_session(test::tumbller_sine_session()));
  Session s = test::tumbller_sine_session();
  s.reference.kind.clear();
  CHECK_THROWS_WITH(validate_session(s), Contains("reference.kind"));
  s = test::tumbller_sine_session();
  s.version = 2;
  CHECK_THROWS_WITH(validate_session(s), Contains("unsupported session version 2"));
  s = test::tumbller_sine_session();
  s.parameters["cart_mass"] = -1.0;  // the model's own range check (make_plant)
  CHECK_THROWS_AS(validate_session(s), InputError);
}

// [SECTION] Closed-loop keys: fallback, decoupled, estimator, disturbances, multi-state references

namespace {

/// kBase with its estimator and simulation sections replaced by the given text.
std::string with_sections(const std::string& estimator, const std::string& simulation) {
  const std::size_t e = kBase.find("estimator:\n");
  REQUIRE(e != std::string::npos);
  return kBase.substr(0, e) + estimator + simulation;
}

const std::string kEstimatorText = R"(estimator:
  kind: kf
  measured: [x, theta]
  measurement_noise: [0.01, 0.02]
  process_noise: [0.001, 0.01, 0.001, 0.01]
  initial_std: [0.1, 0.1, 0.05, 0.05]
  initial_error: [0.05, 0, -0.01, 0]
  horizon: 8
  gate_probability: 0.999
  log: {time: time_s, measurement: [enc_x, imu_theta], input: [force]}
)";

const std::string kSimulationText = R"(simulation:
  duration: 5
  plant: nonlinear
  seed: 7
  substeps: 20
  inner_loop: false
  disturbance: {input_offset: [0.05], input_std: [0.01], state_std: [0, 0.001, 0, 0.002]}
)";

void check_closed_loop_equal(const Session& a, const Session& b) {
  CHECK(a.controller.fallback.kind == b.controller.fallback.kind);
  CHECK(a.controller.fallback.gain.rows() == b.controller.fallback.gain.rows());
  CHECK(a.controller.fallback.gain.cols() == b.controller.fallback.gain.cols());
  if (a.controller.fallback.gain.size() == b.controller.fallback.gain.size())
    CHECK(a.controller.fallback.gain == b.controller.fallback.gain);
  CHECK(a.controller.decoupled == b.controller.decoupled);
  CHECK(a.reference.states == b.reference.states);
  CHECK(a.reference.file == b.reference.file);
  const EstimatorConfig& ea = a.estimator;
  const EstimatorConfig& eb = b.estimator;
  CHECK(ea.kind == eb.kind);
  CHECK(ea.measured == eb.measured);
  CHECK(ea.measurement_noise == eb.measurement_noise);
  CHECK(ea.process_noise == eb.process_noise);
  CHECK(ea.initial_std == eb.initial_std);
  CHECK(ea.initial_error == eb.initial_error);
  CHECK(ea.horizon == eb.horizon);
  CHECK(ea.gate_probability == eb.gate_probability);
  CHECK(ea.log.time == eb.log.time);
  CHECK(ea.log.measurement == eb.log.measurement);
  CHECK(ea.log.input == eb.log.input);
  const SimulationConfig& sa = a.simulation;
  const SimulationConfig& sb = b.simulation;
  CHECK(sa.substeps == sb.substeps);
  CHECK(sa.inner_loop == sb.inner_loop);
  CHECK(sa.disturbance.input_offset == sb.disturbance.input_offset);
  CHECK(sa.disturbance.input_std == sb.disturbance.input_std);
  CHECK(sa.disturbance.state_std == sb.disturbance.state_std);
}

}  // namespace

TEST_CASE("closed-loop keys are read from the file", "[session][closed-loop]") {
  std::string full = with_sections(kEstimatorText, kSimulationText);
  const std::string solver_line = "    settings: {rho: 0.1, eps_abs: 1e-4, max_iter: 4000, warm_start: true}\n";
  REQUIRE(full.find(solver_line) != std::string::npos);
  full.replace(full.find(solver_line), solver_line.size(),
               solver_line + "  fallback:\n    kind: pd\n    gain:\n      - [1, 2.5, -30, -4]\n  decoupled: true\n");
  const Session s = parse_session(full, "closed_loop.yaml");
  CHECK(s.controller.fallback.kind == "pd");
  REQUIRE(s.controller.fallback.gain.rows() == 1);
  REQUIRE(s.controller.fallback.gain.cols() == 4);
  CHECK(s.controller.fallback.gain(0, 2) == -30);
  CHECK(s.controller.decoupled);
  CHECK(s.estimator.kind == "kf");
  CHECK(s.estimator.measured == std::vector<std::string>{"x", "theta"});
  CHECK(s.estimator.measurement_noise == std::vector<double>{0.01, 0.02});
  CHECK(s.estimator.initial_error[2] == -0.01);
  CHECK(s.estimator.horizon == 8);
  CHECK(s.estimator.gate_probability == 0.999);
  CHECK(s.estimator.log.time == "time_s");
  CHECK(s.estimator.log.measurement == std::vector<std::string>{"enc_x", "imu_theta"});
  CHECK(s.estimator.log.input == std::vector<std::string>{"force"});
  CHECK(s.simulation.substeps == 20);
  CHECK_FALSE(s.simulation.inner_loop);
  CHECK(s.simulation.disturbance.input_offset == std::vector<double>{0.05});
  CHECK(s.simulation.disturbance.state_std[3] == 0.002);

  const std::string back = session_to_yaml(s);
  INFO(back);
  const Session again = parse_session(back);
  check_equal(again, s);
  check_closed_loop_equal(again, s);
  CHECK(session_to_yaml(again) == back);  // a fixed point
}

TEST_CASE("session_to_yaml round-trips every closed-loop field", "[session][closed-loop]") {
  Session s = test::tumbller_sine_session();
  s.controller.fallback.kind = "pd";
  s.controller.fallback.gain.resize(1, 4);
  s.controller.fallback.gain << -1.0 / 3.0, 2e-7, 31.25, -4;
  s.controller.decoupled = true;
  s.reference.states = {"theta", "x"};
  s.reference.file = "logs/path with spaces: a.csv";
  s.estimator.kind = "mhe";
  s.estimator.measured = {"theta_dot"};
  s.estimator.measurement_noise = {0.1 + 0.2};
  s.estimator.process_noise = {0, 1e-9, 0.5, 1};
  s.estimator.initial_std = {1, 2, 3, 4};
  s.estimator.initial_error = {-0.5, 0, 0, 1e-12};
  s.estimator.horizon = 12;
  s.estimator.gate_probability = 0.95;
  s.estimator.log.time = "true";  // a YAML word: quoted to stay a text
  s.estimator.log.measurement = {"gyro y"};
  s.estimator.log.input = {"u0"};
  s.simulation.substeps = 3;
  s.simulation.inner_loop = false;
  s.simulation.disturbance.input_offset = {-0.125};
  s.simulation.disturbance.input_std = {0.3};
  s.simulation.disturbance.state_std = {1e-3, 0, 0, 2e-3};
  const std::string yaml = session_to_yaml(s);
  INFO(yaml);
  const Session back = parse_session(yaml);
  check_equal(back, s);
  check_closed_loop_equal(back, s);
  CHECK(session_to_yaml(back) == yaml);
  CHECK_THAT(yaml, Contains("log:\n    time: \"true\"\n"));

  SECTION("defaults are not written, so older files keep their text") {
    const std::string plain = session_to_yaml(test::tumbller_sine_session());
    for (const char* key : {"fallback", "decoupled", "measured", "substeps", "inner_loop", "disturbance",
                            "states:", "file:", "log:", "gate_probability"})
      CHECK_THAT(plain, !Contains(key));
    for (const auto& entry : fs::directory_iterator(test::source_path("sessions"))) {
      if (entry.path().extension() != ".yaml") continue;
      INFO(entry.path().string());
      const Session shipped = load_session(entry.path().string());
      const std::string text = session_to_yaml(shipped);
      check_closed_loop_equal(parse_session(text, "session", shipped.source_dir), shipped);
      CHECK_THAT(text, !Contains("fallback") && !Contains("disturbance"));
    }
  }
  SECTION("hold with a gain keeps the gain") {
    s.controller.fallback.kind = "hold";
    const Session hold = parse_session(session_to_yaml(s));
    CHECK(hold.controller.fallback.kind == "hold");
    CHECK(hold.controller.fallback.gain == s.controller.fallback.gain);
  }
}

TEST_CASE("load_session records the file's directory for relative paths", "[session][closed-loop]") {
  const std::string path = test::source_path("sessions/tumbller_sine.yaml");
  const Session s = load_session(path);
  CHECK(fs::equivalent(fs::path(s.source_dir), fs::path(test::source_path("sessions"))));
  CHECK(parse_session(kBase).source_dir.empty());
  CHECK_THAT(session_to_yaml(s), !Contains(s.source_dir));
}

TEST_CASE("bad closed-loop values are refused at their key path", "[session][closed-loop][bad-input]") {
  const std::string solver_line = "    settings: {rho: 0.1, eps_abs: 1e-4, max_iter: 4000, warm_start: true}\n";
  const auto controller = [&](const std::string& extra) { return edit(solver_line, solver_line + extra); };
  check_error(controller("  fallback:\n    kind: pd\n    gain: [[1, 2, 3, 4], [5, 6, 7, 8]]\n"),
              "controller.fallback.gain",
              "controller.fallback.gain: expected a 1x4 matrix (one row per input), got 2 rows");
  check_error(controller("  fallback:\n    kind: pd\n    gain: [[1, 2, 3]]\n"), "controller.fallback.gain[0]",
              "expected 4 entries (one per state: x, x_dot, theta, theta_dot), got 3");
  check_error(controller("  fallback:\n    kind: pd\n    gain: [1, 2, 3, 4]\n"), "controller.fallback.gain",
              "got a flat list of 4 numbers; write each row as a list");
  check_error(controller("  fallback:\n    kind: pd\n    gain: [[1, 2, 3, 4], 5]\n"), "controller.fallback.gain",
              "got 2 rows");
  check_error(controller("  fallback:\n    kind: pd\n    gain: [[1, .nan, 3, 4]]\n"), "controller.fallback.gain[0][1]",
              "finite");
  check_error(controller("  fallback: {kind: lqr}\n"), "controller.fallback.kind",
              "unknown fallback 'lqr'; expected one of hold, pd");
  check_error(controller("  fallback: {kind: pd, gains: [[1, 2, 3, 4]]}\n"), "controller.fallback.gains",
              "unknown key; expected one of kind, gain");
  check_error(controller("  fallback: pd\n"), "controller.fallback", "expected a mapping");
  check_error(controller("  decoupled: sometimes\n"), "controller.decoupled", "expected true or false");

  const auto estimator = [&](const std::string& body) { return edit("  kind: none\n", body); };
  check_error(estimator("  kind: ukf\n"), "estimator.kind",
              "unknown estimator 'ukf'; expected one of none, kf, ekf, mhe");
  check_error(estimator("  kind: kf\n  measured: [x, z]\n"), "estimator.measured[1]",
              "unknown state 'z'; expected one of x, x_dot, theta, theta_dot");
  check_error(estimator("  kind: kf\n  measured: [x, x]\n"), "estimator.measured[1]", "listed twice");
  check_error(estimator("  kind: kf\n  measured: x\n"), "estimator.measured", "expected a list of state names");
  check_error(estimator("  kind: kf\n  measured: [x, theta]\n  measurement_noise: [0.1, 0.1, 0.1]\n"),
              "estimator.measurement_noise", "expected 2 entries (one per measured state: x, theta), got 3");
  check_error(estimator("  kind: kf\n  measurement_noise: [0.1, 0.1, 0.1]\n"), "estimator.measurement_noise",
              "expected 4 entries (one per measured state: x, x_dot, theta, theta_dot), got 3");
  check_error(estimator("  kind: kf\n  measured: [x]\n  measurement_noise: [0]\n"), "estimator.measurement_noise[0]",
              "must be > 0, got 0 (measured state x)");
  check_error(estimator("  kind: kf\n  process_noise: [0, 0, -1, 0]\n"), "estimator.process_noise[2]", ">= 0");
  check_error(estimator("  kind: kf\n  initial_std: [1, 1]\n"), "estimator.initial_std", "got 2");
  check_error(estimator("  kind: kf\n  initial_error: [0, .inf, 0, 0]\n"), "estimator.initial_error[1]", "finite");
  check_error(estimator("  kind: mhe\n  horizon: 0\n"), "estimator.horizon", ">= 1");
  check_error(estimator("  kind: kf\n  gate_probability: 1.5\n"), "estimator.gate_probability", "[0, 1)");
  check_error(estimator("  kind: kf\n  measured: [x]\n  log: {measurement: [a, b]}\n"), "estimator.log.measurement",
              "expected 1 entries (one per measured state: x), got 2");
  check_error(estimator("  kind: kf\n  log: {input: [a, b]}\n"), "estimator.log.input", "one per input: F");
  check_error(estimator("  kind: kf\n  log: {colums: [a]}\n"), "estimator.log.colums",
              "unknown key; expected one of time, measurement, input");
  check_error(estimator("  kind: kf\n  noise: 1\n"), "estimator.noise", "unknown key; expected one of kind, measured");

  const auto simulation = [&](const std::string& extra) { return edit("  seed: 1\n", "  seed: 1\n" + extra); };
  check_error(simulation("  substeps: 0\n"), "simulation.substeps", "expected an integer >= 1");
  check_error(simulation("  substeps: 2.5\n"), "simulation.substeps", "expected an integer, got '2.5'");
  check_error(simulation("  inner_loop: 3\n"), "simulation.inner_loop", "expected true or false, got '3'");
  check_error(simulation("  disturbance: {input_offset: [1, 2]}\n"), "simulation.disturbance.input_offset",
              "expected 1 entries (one per input: F), got 2");
  check_error(simulation("  disturbance: {state_std: [0, -1, 0, 0]}\n"), "simulation.disturbance.state_std[1]",
              "must be >= 0, got -1 (state x_dot)");
  check_error(simulation("  disturbance: {input_std: [.nan]}\n"), "simulation.disturbance.input_std[0]", "finite");
  check_error(simulation("  disturbance: {offset: [1]}\n"), "simulation.disturbance.offset",
              "expected one of input_offset, input_std, state_std");

  check_error(edit("  state: x\n", "  state: x\n  states: [x, y]\n"), "reference.states[1]", "unknown state 'y'");
  check_error(edit("  state: x\n", "  state: x\n  states: [x, x]\n"), "reference.states[1]", "listed twice");
  check_error(edit("  state: x\n", "  state: x\n  file: [a.csv]\n"), "reference.file", "expected a text value");

  // validate_session checks sessions built in code the same way.
  Session s = test::tumbller_sine_session();
  s.controller.fallback.kind = "pd";
  s.controller.fallback.gain = Eigen::MatrixXd::Zero(4, 1);
  CHECK_THROWS_WITH(validate_session(s),
                    Contains("controller.fallback.gain: expected a 1x4 matrix (one row per input), got a 4x1 matrix"));
  s = test::tumbller_sine_session();
  s.simulation.disturbance.state_std = {1};
  CHECK_THROWS_WITH(validate_session(s), Contains("simulation.disturbance.state_std: expected 4 entries"));
}

TEST_CASE("a session's label is read without checking the rest", "[session]") {
  const SessionLabel label = read_session_label(kBase);
  CHECK(label.name == "Tumbller sine tracking");
  CHECK(label.model == "tumbller");
  CHECK(label.description == "inline test session");
  const SessionLabel unknown = read_session_label("name: Hover\nmodel: {name: hovercraft}\ncontroller: 3\n");
  CHECK(unknown.name == "Hover");
  CHECK(unknown.model == "hovercraft");
  CHECK(unknown.description.empty());
  CHECK(read_session_label("model: tumbller").model == "tumbller");
  CHECK(read_session_label("name: [a, b]\nmodel: {name: [x]}").name.empty());
  CHECK(read_session_label("name: [a, b]\nmodel: {name: [x]}").model.empty());
  CHECK(read_session_label("model: [").model.empty());  // not YAML
  CHECK(read_session_label("- 1").name.empty());        // not a mapping
}
