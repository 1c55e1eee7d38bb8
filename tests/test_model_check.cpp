// Model diagnostics (mpc/sim/model_check.hpp) on small linear systems whose answers are known.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>

#include "mpc/session/build_scenario.hpp"
#include "mpc/sim/model_check.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

using namespace mpc;

namespace {

/// A continuous linear model as a session: `model` is the text under `model:` after kind and
/// time (states, inputs, A, B, ...), `controller` the bounds and weights.
Session linear_session(const std::string& model, const std::string& controller, const std::string& rest = "") {
  const std::string text = "version: 1\nname: check test\nmodel:\n  kind: linear\n" + model +
                           "controller:\n  horizon: 20\n  solver: {name: ipm}\n" + controller +
                           (rest.empty() ? "reference: {kind: constant}\n" : rest) +
                           "simulation: {duration: 4, plant: linear}\n";
  return parse_session(text, "check test");
}

const ModelFinding* finding(const ModelReport& r, const std::string& topic, Severity severity) {
  for (const auto& f : r.findings)
    if (f.topic == topic && f.severity == severity) return &f;
  return nullptr;
}

const std::string kDoubleIntegrator =
    "  states: [{name: p, unit: m}, {name: v, unit: m/s}]\n  inputs: [{name: u, unit: m/s^2}]\n"
    "  A: [[0, 1], [0, 0]]\n  B: [[0], [1]]\n";

}  // namespace

TEST_CASE("the modes of a double integrator and of a damped oscillator", "[model-check]") {
  SECTION("double integrator: two modes at 0, sampled at 1") {
    const ModelReport r = check_model(
        build_scenario(linear_session(kDoubleIntegrator, "  dt: 0.1\n  Q: [1, 1]\n  QN: [10, 10]\n  R: [1]\n")));
    REQUIRE(r.has_continuous);
    REQUIRE(r.continuous_eigenvalues.size() == 2);
    for (int i = 0; i < 2; ++i) {
      CHECK(std::abs(r.continuous_eigenvalues(i)) < 1e-12);
      CHECK(std::abs(r.discrete_eigenvalues(i) - 1.0) < 1e-9);
    }
    CHECK(r.controllability_rank == 2);
    CHECK(r.observability_rank == 2);
    CHECK(r.fastest_mode < 1e-12);
    CHECK(r.warnings() == 0);
  }
  SECTION("oscillator x'' = -4 x - 0.4 x' + u: -0.2 ± 1.99i, sampled as exp(λ dt)") {
    const ModelReport r = check_model(
        build_scenario(linear_session("  states: [x, xd]\n  inputs: [u]\n  A: [[0, 1], [-4, -0.4]]\n  B: [[0], [1]]\n",
                                      "  dt: 0.1\n  Q: [1, 1]\n  QN: [10, 10]\n  R: [1]\n")));
    const double w = std::sqrt(4.0 - 0.04);
    REQUIRE(r.continuous_eigenvalues.size() == 2);
    CHECK(r.continuous_eigenvalues(0).real() == Approx(-0.2));
    CHECK(std::abs(r.continuous_eigenvalues(0).imag()) == Approx(w));
    CHECK(std::abs(r.continuous_eigenvalues(1) - std::conj(r.continuous_eigenvalues(0))) < 1e-12);
    for (int i = 0; i < 2; ++i)
      CHECK(std::abs(r.discrete_eigenvalues(i) - std::exp(r.continuous_eigenvalues(i) * 0.1)) < 1e-9);
    CHECK(r.fastest_mode == Approx(2.0));  // |λ| = sqrt(0.04 + 3.96)
    CHECK(r.dt_fastest == Approx(0.2));
    CHECK(r.controllability_rank == 2);
  }
}

TEST_CASE("controllability rank counts the reachable subspace, also of a sampled A close to I", "[model-check]") {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 1, 1, 0, 1;
  B << 1, 0;  // an eigenvector of A: the second state is never reached
  CHECK(controllability_rank(A, B) == 1);
  B << 0, 1;
  CHECK(controllability_rank(A, B) == 2);
  // Six integrators in a chain sampled at 1 ms: [B, AB, ...] has columns of size dt^6 / 720.
  ContinuousModel chain;
  chain.A = Eigen::MatrixXd::Zero(6, 6);
  for (int i = 0; i < 5; ++i) chain.A(i, i + 1) = 1.0;
  chain.B = Eigen::MatrixXd::Zero(6, 1);
  chain.B(5, 0) = 1.0;
  const LinearModel d = discretize_zoh(chain, 1e-3);
  CHECK(controllability_rank(d.A, d.B) == 6);
  CHECK(controllability_rank(d.A, Eigen::MatrixXd::Zero(6, 1)) == 0);
  // Observability is the dual: measuring the chain's head sees all of it, its tail only itself.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(1, 6);
  C(0, 0) = 1;
  CHECK(controllability_rank(d.A.transpose(), C.transpose()) == 6);
  C.setZero();
  C(0, 5) = 1;
  CHECK(controllability_rank(d.A.transpose(), C.transpose()) == 1);
}

TEST_CASE("a state no input reaches lowers the rank and is named", "[model-check]") {
  const std::string controller = "  dt: 0.05\n  Q: [1, 1, 1]\n  QN: [10, 10, 10]\n  R: [1]\n";
  SECTION("a decaying one: stabilisable") {
    const ModelReport r = check_model(build_scenario(linear_session(
        "  states: [p, v, w]\n  inputs: [u]\n  A: [[0, 1, 0], [0, 0, 0], [0, 0, -1]]\n  B: [[0], [1], [0]]\n",
        controller)));
    CHECK(r.controllability_rank == 2);
    REQUIRE(r.uncontrollable.size() == 1);
    CHECK(std::abs(r.uncontrollable[0].eigenvalue - std::exp(-0.05)) < 1e-9);
    CHECK(r.uncontrollable[0].stable);
    CHECK(r.uncontrollable[0].states == std::vector<std::string>{"w"});
    const ModelFinding* f = finding(r, "controllability", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message,
               Catch::Contains("rank 2 of 3") && Catch::Contains("on w") && Catch::Contains("stabilisable"));
  }
  SECTION("a growing one: neither stabilisable nor steerable") {
    const ModelReport r = check_model(build_scenario(linear_session(
        "  states: [p, v, w]\n  inputs: [u]\n  A: [[0, 1, 0], [0, 0, 0], [0, 0, 2]]\n  B: [[0], [1], [0]]\n",
        controller)));
    CHECK(r.controllability_rank == 2);
    REQUIRE(r.uncontrollable.size() == 1);
    CHECK_FALSE(r.uncontrollable[0].stable);
    const ModelFinding* f = finding(r, "controllability", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message, Catch::Contains("neither stabilise nor steer"));
  }
}

TEST_CASE("observability uses the estimator's measured states", "[model-check]") {
  const std::string controller = "  dt: 0.1\n  Q: [1, 1]\n  QN: [10, 10]\n  R: [1]\n";
  const std::string rest = "reference: {kind: constant}\nestimator: {kind: kf, measured: [";
  const ModelReport velocity =
      check_model(build_scenario(linear_session(kDoubleIntegrator, controller, rest + "v]}\n")));
  CHECK(velocity.measured == std::vector<std::string>{"v"});
  CHECK(velocity.observability_rank == 1);
  REQUIRE(velocity.unobservable.size() == 1);
  CHECK(velocity.unobservable[0].states == std::vector<std::string>{"p"});
  CHECK(finding(velocity, "observability", Severity::warning) != nullptr);
  const ModelReport position =
      check_model(build_scenario(linear_session(kDoubleIntegrator, controller, rest + "p]}\n")));
  CHECK(position.observability_rank == 2);
  CHECK(finding(position, "observability", Severity::warning) == nullptr);
}

TEST_CASE("a mode fast against dt is warned about, with the Euler-vs-ZOH difference for Euler", "[model-check]") {
  const std::string model = "  states: [x]\n  inputs: [u]\n  A: [[-50]]\n  B: [[50]]\n";
  const std::string controller = "  Q: [1]\n  QN: [10]\n  R: [1]\n";
  SECTION("ZOH at dt |λ| = 1") {
    const ModelReport r = check_model(build_scenario(linear_session(model, "  dt: 0.02\n" + controller)));
    CHECK(r.fastest_mode == Approx(50));
    CHECK(r.dt_fastest == Approx(1.0));
    const ModelFinding* f = finding(r, "sampling", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message, Catch::Contains("dt·|λ| = 1 > 0.5") && Catch::Contains("ZOH is exact") &&
                               Catch::Contains("too coarse to control the mode"));
  }
  SECTION("forward Euler at dt |λ| = 1") {
    const ModelReport r =
        check_model(build_scenario(linear_session(model + "  discretization: euler\n", "  dt: 0.02\n" + controller)));
    const double zoh = std::exp(-1.0), euler = 0.0;  // 1 + λ dt
    CHECK(r.euler_zoh_difference == Approx(std::abs(euler - zoh) / zoh));
    const ModelFinding* f = finding(r, "sampling", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message,
               Catch::Contains("forward Euler is inaccurate beyond dt·|λ| ~ 1") && Catch::Contains("100 %"));
  }
  SECTION("no warning at dt |λ| = 0.25") {
    const ModelReport r = check_model(build_scenario(linear_session(model, "  dt: 0.005\n" + controller)));
    CHECK(finding(r, "sampling", Severity::warning) == nullptr);
    CHECK(finding(r, "sampling", Severity::info) != nullptr);
  }
}

TEST_CASE("a reference whose rest point is outside the bounds is warned with its time and state", "[model-check]") {
  SECTION("a state bound (tests/data/linear_check_problems.yaml)") {
    const ModelReport r =
        check_model(build_scenario(load_session(test::source_path("tests/data/linear_check_problems.yaml"))));
    REQUIRE(r.out_of_bounds.size() == 1);
    const SteadyStateBoundIssue& b = r.out_of_bounds[0];
    CHECK(b.signal == "p");
    CHECK_FALSE(b.input);
    CHECK(b.above);
    CHECK(b.first_time == Approx(1.0));
    CHECK(b.first_value == Approx(2.0));
    CHECK(b.bound == 1.5);
    CHECK(b.samples == 150);  // t = 1 s .. 3.98 s at 50 Hz
    const ModelFinding* f = finding(r, "steady_state", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message, Catch::Contains("at t = 1 s") && Catch::Contains("state p = 2 m") &&
                               Catch::Contains("above its bound 1.5 m (state_max)"));
    // The same file's other findings: T no input reaches, and its mode is fast for dt.
    CHECK(r.controllability_rank == 2);
    CHECK(finding(r, "sampling", Severity::warning) != nullptr);
    CHECK(r.warnings() == 3);
  }
  SECTION("an input bound: holding x = 5 needs u = 5 > 3") {
    const ModelReport r = check_model(build_scenario(
        linear_session("  states: [{name: x, unit: m}]\n  inputs: [{name: u, unit: N}]\n  A: [[-1]]\n  B: [[1]]\n",
                       "  dt: 0.05\n  Q: [1]\n  QN: [10]\n  R: [0.01]\n  bounds: {input_min: [-3], input_max: [3]}\n",
                       "reference: {kind: step, state: x, size: 5, time: 2}\n")));
    REQUIRE(r.out_of_bounds.size() == 1);
    CHECK(r.out_of_bounds[0].signal == "u");
    CHECK(r.out_of_bounds[0].input);
    CHECK(r.out_of_bounds[0].first_time == Approx(2.0));
    CHECK(r.out_of_bounds[0].first_value == Approx(5.0));
    const ModelFinding* f = finding(r, "steady_state", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message, Catch::Contains("at t = 2 s") && Catch::Contains("input u = 5 N") &&
                               Catch::Contains("above its bound 3 N (input_max)"));
  }
}

TEST_CASE("references that cannot be held are warned about", "[model-check]") {
  SECTION("no steady state at all: a drift no input cancels") {
    const ModelReport r = check_model(build_scenario(
        linear_session("  states: [x, y]\n  inputs: [u]\n  A: [[0, 0], [0, 0]]\n  B: [[0], [1]]\n  c: [1, 0]\n",
                       "  dt: 0.1\n  Q: [1, 1]\n  QN: [10, 10]\n  R: [1]\n")));
    CHECK_FALSE(r.steady_state_exists);
    const ModelFinding* f = finding(r, "steady_state", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message, Catch::Contains("no steady state"));
  }
  SECTION("a held reference one input cannot make a rest point: x = 1 and y = -1 with x' = -x + u, y' = -y + u") {
    const ModelReport r = check_model(build_scenario(linear_session(
        "  states: [x, y]\n  inputs: [u]\n  A: [[-1, 0], [0, -1]]\n  B: [[1], [1]]\n",
        "  dt: 0.1\n  Q: [1, 1]\n  QN: [10, 10]\n  R: [1]\n", "reference: {kind: constant, base: [1, -1]}\n")));
    REQUIRE(r.misses.size() == 2);
    CHECK(r.misses[0].state == "x");
    CHECK(r.misses[0].value == Approx(0.0).margin(1e-12));  // the best fit with equal weights: u = 0
    CHECK(r.misses[0].max_miss == Approx(1.0));
    CHECK(r.misses[0].held_samples == r.steady_state_samples);
    const ModelFinding* f = finding(r, "steady_state", Severity::warning);
    REQUIRE(f != nullptr);
    CHECK_THAT(f->message, Catch::Contains("not a rest point where it holds still"));
  }
}

TEST_CASE("the Tumbller sine session: four modes, controllable, no warning", "[model-check]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  const ModelReport r = check_model(sc);
  CHECK(r.nx == 4);
  CHECK(r.continuous_eigenvalues.size() == 4);
  CHECK(r.discrete_eigenvalues.size() == 4);
  CHECK(r.continuous_eigenvalues(0).real() > 0);  // the upright pendulum: one unstable mode, listed first
  CHECK(std::abs(r.discrete_eigenvalues(0)) > 1);
  CHECK(r.controllability_rank == 4);
  CHECK(r.observability_rank == 4);
  CHECK(r.unconstrained_radius == sc.unconstrained_radius);
  CHECK(r.steady_state_samples == 1000);
  CHECK(r.out_of_bounds.empty());
  CHECK(r.warnings() == 0);
  const auto j = nlohmann::json::parse(model_report_json(r));
  CHECK(j["controllability_rank"] == 4);
  CHECK(j["continuous_eigenvalues"].size() == 4);
  CHECK(j["states"][0]["unit"] == "m");
  CHECK(j["warnings"] == 0);
  const std::string text = model_report_text(r);
  CHECK_THAT(text, Catch::Contains("controllability rank of (A_d, B_d): 4 of 4"));
}
