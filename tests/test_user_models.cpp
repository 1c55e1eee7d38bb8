// Models written in sessions: the shipped examples against bounds that follow from their
// physics, the equation-written Tumbller against the compiled one, the recorded QPs against
// what the controller solved, and the errors of every new key.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "mpc/common/error.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/model/matrix_file.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/solvers/solver_factory.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;

namespace {

Session shipped(const char* file) { return load_session(test::source_path(std::string("sessions/") + file)); }

int index_of(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  FAIL("no signal " << name);
  return -1;
}

/// The message of the InputError parse_session throws for `text` (its model files beside `dir`).
std::string parse_error(const std::string& text, const std::string& dir = "") {
  try {
    parse_session(text, "bad.yaml", dir);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("the session was accepted:\n" << text);
  return "";
}

constexpr const char* kRest = R"(controller:
  dt: 0.1
  horizon: 10
  Q: [1, 1]
  QN: [10, 10]
  R: [1]
reference: {kind: constant}
simulation: {duration: 1, plant: linear}
)";

std::string linear_session(const std::string& model_keys) { return "model:\n  kind: linear\n" + model_keys + kRest; }

std::string pendulum_session(const std::string& omega_equation, const std::string& extra = "") {
  return "model:\n  kind: nonlinear\n  states: [theta, omega]\n  inputs: [tau]\n"
         "  parameters: {g: 9.81, l: 0.5}\n  dynamics:\n    theta: \"omega\"\n    omega: \"" +
         omega_equation + "\"\n" + extra + kRest;
}

}  // namespace

TEST_CASE("the Tumbller written as equations is the compiled Tumbller", "[user-model][nonlinear]") {
  Session compiled = shipped("tumbller_sine.yaml");
  compiled.simulation.plant = "nonlinear";
  const Session equations = shipped("tumbller_equations.yaml");
  const Scenario a = build_scenario(compiled), b = build_scenario(equations);
  const double scale = a.continuous.A.cwiseAbs().maxCoeff();
  CHECK((a.continuous.A - b.continuous.A).cwiseAbs().maxCoeff() <= 1e-10 * scale);
  CHECK((a.continuous.B - b.continuous.B).cwiseAbs().maxCoeff() <= 1e-10 * a.continuous.B.cwiseAbs().maxCoeff());
  CHECK(b.continuous.c.cwiseAbs().maxCoeff() <= 1e-12);
  CHECK((a.problem.model.A - b.problem.model.A).cwiseAbs().maxCoeff() <= 1e-10);

  // The nonlinear plants at the same (x, u) away from upright.
  Eigen::VectorXd x(4), u(1), fa(4), fb(4);
  x << 0.1, -0.3, 0.4, 1.2;
  u << 0.7;
  a.plant->dynamics(0, x, u, fa);
  b.plant->dynamics(0, x, u, fb);
  CHECK((fa - fb).cwiseAbs().maxCoeff() <= 1e-12 * fa.cwiseAbs().maxCoeff());

  Simulator sa(a), sb(b);
  const Trace& ta = sa.run();
  const Trace& tb = sb.run();
  REQUIRE(ta.steps() == tb.steps());
  CHECK((ta.x - tb.x).cwiseAbs().maxCoeff() <= 1e-10);
  CHECK((ta.u - tb.u).cwiseAbs().maxCoeff() <= 1e-10);
  CHECK((ta.outputs - tb.outputs).cwiseAbs().maxCoeff() <= 1e-10);  // the motor voltage equation
}

TEST_CASE("the DC motor servo stays under the speed its voltage limit allows", "[user-model][linear]") {
  // Both poles of omega/V are real (s^2 + 12 s + 20.02: -2.0, -10.0), so the speed response to
  // a bounded voltage never exceeds the steady speed at the bound: K Vmax / (b R + K^2).
  const double J = 0.01, b = 0.1, K = 0.01, R = 1.0, L = 0.5, v_max = 12.0;
  const double omega_max = K * v_max / (b * R + K * K);
  for (const char* file : {"dc_motor_servo.yaml", "dc_motor_mat.yaml"}) {
    INFO(file);
    const Session s = shipped(file);
    const Scenario sc = build_scenario(s);
    Eigen::Matrix3d A;
    A << 0, 1, 0, 0, -b / J, K / J, 0, -K / L, -R / L;
    CHECK((sc.continuous.A - A).cwiseAbs().maxCoeff() <= 1e-15);
    CHECK(sc.continuous.B(2, 0) == Approx(1 / L));
    Simulator sim(sc);
    const Trace& tr = sim.run();
    const int w = index_of(tr.state_names, "omega"), th = index_of(tr.state_names, "theta");
    CHECK(tr.x.row(w).cwiseAbs().maxCoeff() <= omega_max);
    CHECK(tr.u.cwiseAbs().maxCoeff() <= v_max + 1e-9);
    // The shaft cannot turn faster than omega_max: from rest at t = 0 the angle is at most
    // omega_max t.
    for (int k = 0; k < tr.steps(); ++k) CHECK(tr.x(th, k) <= omega_max * tr.t(k) + 1e-12);
    CHECK(std::abs(tr.x(th, tr.steps() - 1) - 1.0) < 1e-3);
    REQUIRE(tr.output_names == std::vector<std::string>{"shaft_angle"});
    CHECK((tr.outputs.row(0) - tr.x.row(th)).cwiseAbs().maxCoeff() == 0.0);  // y = C x, C = [1 0 0]
  }
  // The .mat file holds the same matrices as the inline session.
  const Scenario inline_sc = build_scenario(shipped("dc_motor_servo.yaml"));
  const Scenario mat_sc = build_scenario(shipped("dc_motor_mat.yaml"));
  CHECK(inline_sc.problem.model.A == mat_sc.problem.model.A);
  CHECK(inline_sc.problem.model.B == mat_sc.problem.model.B);
}

TEST_CASE("the drone with gravity as an input hovers on the thrust m g", "[user-model][linear]") {
  const Session s = shipped("drone6_euler.yaml");
  const Scenario sc = build_scenario(s);
  const double dt = 0.1;
  // Forward Euler: Ad = I + A dt, Bd = B dt exactly.
  CHECK((sc.problem.model.A - (Eigen::MatrixXd::Identity(6, 6) + sc.continuous.A * dt)).cwiseAbs().maxCoeff() == 0.0);
  CHECK((sc.problem.model.B - sc.continuous.B * dt).cwiseAbs().maxCoeff() == 0.0);
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const int fz = index_of(tr.input_names, "Fz"), fx = index_of(tr.input_names, "Fx");
  const int g = index_of(tr.input_names, "g"), w = index_of(tr.input_names, "w");
  // m = 1 kg: holding z needs Fz = m g at every step (z starts at its reference, at rest), and
  // on the circle the mean of Fx is -m w (the wind) since the path's mean acceleration is zero.
  for (int k = 0; k < tr.steps(); ++k) {
    CHECK(std::abs(tr.u(fz, k) - 9.81) < 1e-6);
    CHECK(tr.u(g, k) == 9.81);
    CHECK(tr.u(w, k) == 0.5);
  }
  const int per_lap = 100;  // 10 s period at 0.1 s
  double mean_fx = 0;
  for (int k = tr.steps() - per_lap; k < tr.steps(); ++k) mean_fx += tr.u(fx, k) / per_lap;
  CHECK(mean_fx == Approx(-0.5).margin(0.01));
  // Step 0's plan follows the model it was planned on.
  const auto X = tr.predicted_states(0);
  const auto U = tr.predicted_inputs(0);
  const LinearModel& m = sc.problem.model;
  for (int k = 0; k < sc.problem.horizon; ++k) {
    const Eigen::VectorXd next = m.A * X.col(k) + m.B * U.col(k) + m.c;
    CHECK((next - X.col(k + 1)).cwiseAbs().maxCoeff() <= 1e-6);
  }
}

TEST_CASE("the two-link arm holds its pose with the torques gravity needs", "[user-model][nonlinear]") {
  const Session s = shipped("arm2_equations.yaml");
  const Scenario sc = build_scenario(s);
  const double m1 = 1.0, m2 = 0.8, l1 = 0.5, lc1 = 0.25, lc2 = 0.2, g = 9.81;
  const auto gravity = [&](double q1, double q2) {
    return Eigen::Vector2d((m1 * lc1 + m2 * l1) * g * std::cos(q1) + m2 * lc2 * g * std::cos(q1 + q2),
                           m2 * lc2 * g * std::cos(q1 + q2));
  };
  // trim: the operating input is the static torque at the operating pose.
  CHECK((sc.plant->operating_input() - gravity(0.5, 0.8)).cwiseAbs().maxCoeff() <= 1e-12);
  CHECK(sc.plant->operating_point_is_equilibrium());
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const int last = tr.steps() - 1;
  // At rest at the end, whatever pose the loop reached: tau = G(q).
  CHECK(std::abs(tr.x(2, last)) < 1e-6);
  CHECK(std::abs(tr.x(3, last)) < 1e-6);
  const Eigen::Vector2d held(tr.u(0, last), tr.u(1, last));
  CHECK((held - gravity(tr.x(0, last), tr.x(1, last))).cwiseAbs().maxCoeff() < 1e-5);
  CHECK(std::abs(tr.x(0, last) - 0.8) < 0.005);  // the shoulder moved by 0.3 rad
}

namespace {

/// Re-solves recorded steps exactly (ipm) and compares their first input with the applied one.
void check_recorded_steps(const Session& s, std::initializer_list<int> steps, double tol) {
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  const Trace& tr = sim.run();
  QpSequence seq = record_qp_sequence(s, 100);
  SolverConfig exact;
  exact.name = "ipm";
  const SparseLayout layout(sc.problem.nx(), sc.problem.nu(), sc.problem.horizon);
  for (int k : steps) {
    INFO("step " << k);
    seq.select_step(k);
    auto solver = make_solver(exact);
    REQUIRE(solver->setup(seq.first) == SolveStatus::unsolved);
    const QpResult& r = solver->solve();
    REQUIRE(is_success(r.status));
    const Eigen::VectorXd u0 = r.x.segment(layout.input(0), sc.problem.nu());
    CHECK((u0 - tr.u.col(k)).cwiseAbs().maxCoeff() < tol);
  }
}

}  // namespace

TEST_CASE("a recorded QP re-solved gives the command the controller applied", "[user-model][qp-record]") {
  // drone_step's thrust reference is the hover thrust (the operating input): the recorded QPs
  // must carry it, or a re-solve commands another thrust.
  check_recorded_steps(shipped("drone_step.yaml"), {0, 5, 29}, 2e-3);
  // Under a first-order hold the QP starts from x̂ − Γ2 u (the last command), as the controller's.
  Session foh = shipped("dc_motor_servo.yaml");
  foh.linear_model.discretization = "foh";
  foh.user_model.reset();
  REQUIRE(build_scenario(foh).problem.model.hold_offset.size() > 0);
  check_recorded_steps(foh, {0, 56, 60, 64, 70}, 1e-3);  // the voltage is off its bounds there
}

TEST_CASE("reference.inputs sets u_ref, the operating input fills the rest", "[user-model][reference]") {
  ReferenceConfig c;
  c.kind = "constant";
  InputReference constant;
  constant.input = "Fz";
  constant.value = 12.0;
  InputReference sine;
  sine.input = "Fx";
  sine.constant = false;
  sine.signal.kind = "sine";
  sine.signal.params = {{"amplitude", 2.0}, {"omega", 1.0}};
  c.inputs = {constant, sine};
  const Eigen::Vector3d u_op(0.5, 9.81, -1.0);
  const auto ref = make_reference(c, {"x"}, {"Fx", "Fz", "Fy"}, u_op);
  Eigen::VectorXd u(3);
  ref->input(0.3, u);
  CHECK(u(0) == Approx(0.5 + 2.0 * std::sin(0.3)));  // offset defaults to the operating input
  CHECK(u(1) == 12.0);
  CHECK(u(2) == -1.0);
  c.inputs[0].input = "thrust";
  CHECK_THROWS_WITH(make_reference(c, {"x"}, {"Fx", "Fz", "Fy"}, u_op),
                    Contains("reference.inputs.thrust") && Contains("Fx, Fz, Fy"));
}

TEST_CASE("user models round-trip through session_to_yaml", "[user-model][session]") {
  for (const char* file : {"dc_motor_servo.yaml", "dc_motor_mat.yaml", "drone6_euler.yaml", "arm2_equations.yaml",
                           "tumbller_equations.yaml"}) {
    INFO(file);
    const Session s = shipped(file);
    const std::string text = session_to_yaml(s);
    INFO(text);
    const Session back = parse_session(text, file, s.source_dir);
    CHECK(session_to_yaml(back) == text);
    CHECK(back.model_kind == s.model_kind);
    const Scenario a = build_scenario(s), b = build_scenario(back);
    CHECK(a.problem.model.A == b.problem.model.A);
    CHECK(a.problem.model.B == b.problem.model.B);
    CHECK(a.problem.model.c == b.problem.model.c);
  }
}

TEST_CASE("bad user models name the key and the fix", "[user-model][errors]") {
  const test::TempDir dir;
  CHECK_THAT(parse_error(linear_session("  A: [[0, 1, 0], [0, 0, 1]]\n  B: [[0], [1]]\n")),
             Contains("model.A") && Contains("square") && Contains("2x3"));
  CHECK_THAT(parse_error(linear_session("  A: [[0, 1], [0, 0]]\n  B: [[0], [1], [2]]\n")),
             Contains("model.B") && Contains("expected 2 rows (one per state), got 3"));
  CHECK_THAT(parse_error(linear_session("  A: [[0, 1], [0, 0]]\n  B: [[0], [1]]\n  C: [[1, 0, 0]]\n")),
             Contains("model.C") && Contains("expected 2 columns (one per state), got 3"));
  CHECK_THAT(parse_error(linear_session("  A: [[0, 1], [0, .nan]]\n  B: [[0], [1]]\n")),
             Contains("model.A") && Contains("(1, 1)") && Contains("finite"));
  dir.write("A.csv", "0, 1\n0, nan\n");
  CHECK_THAT(parse_error(linear_session("  A: A.csv\n  B: [[0], [1]]\n"), dir.path.string()),
             Contains("model.A") && Contains("A.csv") && Contains("nan"));
  write_mat_file(dir.file("onlyB.mat"), {{"B", Eigen::MatrixXd::Ones(2, 1)}});
  CHECK_THAT(parse_error(linear_session("  file: onlyB.mat\n"), dir.path.string()),
             Contains("model.file") && Contains("holds no A") && Contains("B"));
  CHECK_THAT(parse_error(linear_session("  time: discrete\n  dt: 0.05\n  A: [[1, 0.1], [0, 1]]\n  B: [[0], [0.1]]\n")),
             Contains("model.dt") && Contains("controller.dt: 0.05"));
  CHECK_THAT(parse_error(linear_session("  discretization: bilinear\n  A: [[0, 1], [0, 0]]\n  B: [[0], [1]]\n")),
             Contains("model.discretization") && Contains("zoh, euler, tustin, foh"));

  CHECK_THAT(parse_error(pendulum_session("-g/l*sin(thta) + tau")),
             Contains("model.dynamics.omega") && Contains("thta") && Contains("theta"));
  CHECK_THAT(parse_error(pendulum_session("-g/l*sin(theta)) + tau")),
             Contains("model.dynamics.omega") && Contains("column"));
  CHECK_THAT(parse_error(pendulum_session("-g/l*sin(theta) + tau/theta")),
             Contains("model.dynamics.omega") && Contains("operating point") && Contains("theta = 0"));
  CHECK_THAT(parse_error(pendulum_session("-g/l*sin(theta)")), Contains("model.inputs") && Contains("no input acts"));
  CHECK_THAT(parse_error(pendulum_session("-g/l*sin(theta) + tau", "  operating_point: {trim: {inputs: [F]}}\n")),
             Contains("model.operating_point.trim.inputs[0]") && Contains("tau"));
  // A trim that balances the pendulum at 0.5 rad: tau = g/l sin(0.5) (unit mass and length here).
  const Session held = parse_session(
      pendulum_session("-g/l*sin(theta) + tau", "  operating_point: {state: [0.5, 0], trim: {inputs: [tau]}}\n"),
      "held.yaml");
  CHECK(build_scenario(held).plant->operating_input()(0) == Approx(9.81 / 0.5 * std::sin(0.5)).epsilon(1e-12));
}

TEST_CASE("a saved session names its model files from its new folder", "[user-model][session]") {
  const test::TempDir dir;
  const Session s = shipped("dc_motor_mat.yaml");
  std::filesystem::create_directories(dir.path / "elsewhere");
  const std::string path = dir.file("elsewhere/tuned.yaml");
  save_session(s, path);
  const Session back = load_session(path);
  CHECK(back.linear_model.file != s.linear_model.file);
  CHECK(build_scenario(back).problem.model.A == build_scenario(s).problem.model.A);
}
