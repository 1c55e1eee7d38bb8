// Every shipped session replays from its YAML file with asserted metrics. A session without
// an entry here fails the test, so a new session must state its bounds and why.
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <map>

#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

using namespace mpc;

namespace {

struct Expectation {
  std::string why;
  std::map<std::string, double> max_rmse;         ///< state name -> bound
  double max_abs_u = 0;                           ///< bound on every input's |u| (0 = from the session's bounds)
  std::map<std::string, double> max_final_error;  ///< state name -> bound on |x − ref| at the last step
  std::map<std::string, double> max_estimation_rmse = {};  ///< state name -> bound on RMS of x − x̂
  double settle_time = 0;                                  ///< [s] start of the max_error_after window
  std::map<std::string, double> max_error_after = {};      ///< state name -> bound on |x − ref| for t ≥ settle_time
};

const std::map<std::string, Expectation>& expectations() {
  static const std::map<std::string, Expectation> e = {
      {"tumbller_sine.yaml",
       {"x = 0.3 sin(0.8 t) is slow for the cart (peak 0.19 m/s^2); measured RMSE 0.011 m",
        {{"x", 0.02}, {"theta", 0.05}},
        0,
        {{"x", 0.02}}}},
      {"ballbot_ramp.yaml",
       {"0.1 m/s ball ramp (1.312 rad/s in theta) from t = 1 s, N = 200; theta_dot's reference stays 0 so it is "
        "not bounded; measured theta RMSE 0.040 rad (3 mm, the approach), 2.9 mm error at the end, phi RMSE "
        "0.0028 rad, max |u| 0.110 (phi_sp)",
        {{"theta", 0.06}, {"phi", 0.01}},
        0.2,
        {{"theta", 0.1}}}},
      {"ballbot_step.yaml",
       {"2 m step (26.25 rad) at t = 1 s previewed over the 2 s horizon: ball backs up, leans 0.275 rad (bound "
        "0.3), settles by ~2.5 s; theta RMSE is the step itself (measured 2.27 rad), final error 0.4 mm "
        "(0.0053 rad); max |u| 1.07 (phi_sp at t = 0)",
        {{"theta", 2.6}, {"phi", 0.11}},
        1.3,
        {{"theta", 0.02}}}},
      {"tumbller_replay.yaml",
       {"the sine of tumbller_sine.yaml on the nonlinear plant, the controller seeing a Kalman filter's estimate "
        "from noisy encoder, accelerometer tilt and gyro; measured x RMSE 0.0110 m, theta 0.027 rad, estimation "
        "RMSE in x 1.9e-4 m (the encoder noise is 5e-4 m: the filter must beat its sensor)",
        {{"x", 0.02}, {"theta", 0.05}},
        0,
        {{"x", 0.02}},
        {{"x", 5e-4}}}},
      {"drone_spiral.yaml",
       {"rising spiral, 1 m radius, 8 s per turn, 0.1 m/s climb, positions and velocities referenced, from the start "
        "point; nonlinear plant with the 400 Hz attitude PD loop; measured RMSE x 2.0 mm, y 3.3 mm, z 1.4 mm, "
        "final error 2.3 mm",
        {{"x", 0.01}, {"y", 0.01}, {"z", 0.005}},
        0,
        {{"x", 0.01}, {"y", 0.01}, {"z", 0.005}}}},
      {"drone_out_and_back.yaml",
       {"3 m out at 1 m/s, 2 s dwell, back: the velocity reference jumps (infeasible corners); measured x RMSE "
        "9.0 mm, max 5.1 cm at the corners, back at the start within 0.1 mm",
        {{"x", 0.03}, {"y", 1e-6}, {"z", 0.01}},
        0,
        {{"x", 0.005}}}},
      {"drone_sawtooth.yaml",
       {"y sawtooth +-0.75 m, 4 s period: the 1.5 m jump back cannot be followed (tilt limit 20 deg), so the RMSE "
        "is the jumps themselves (measured 0.346 m); the bound catches a controller that stops tracking the ramps "
        "(holding y = 0 gives about 0.42 m: 0.75/sqrt(3) over the 14 s of sawtooth); z stays within 1.5 cm",
        {{"y", 0.4}, {"z", 0.01}, {"x", 1e-6}},
        0,
        {{"y", 0.25}, {"z", 0.02}}}},
      {"drone_racetrack.yaml",
       {"one lap of the 6 m x 3 m stadium at 1.5 m/s, then an abrupt stop; measured RMSE x 1.4 cm, y 3.9 mm; stops "
        "within 0.5 mm of the end point",
        {{"x", 0.03}, {"y", 0.01}, {"z", 0.01}},
        0,
        {{"x", 0.005}, {"y", 0.005}}}},
      {"diffdrive_goal.yaml",
       {"unicycle from (0.1, 0.1) heading 0 to the goal (1.5, 1.5), heading free (unweighted); the MPC plans on "
        "the model linearized about driving at 45 deg, so it ends 2.7 cm short in x and y; RMSE is the approach "
        "itself (0.41 / 0.47 m)",
        {{"x", 0.5}, {"y", 0.55}},
        0,
        {{"x", 0.05}, {"y", 0.05}}}},
      {"ballbot_circle.yaml",
       {"3D ballbot (two planar MPCs) from the centre onto a 1 m circle, 12 s per turn; the paper's claim is "
        "+-0.05 m after the approach: |theta - ref| <= 0.05 m / r = 0.656 rad per axis from t = 2.5 s (measured "
        "0.13 / 0.046 rad, 1 cm / 3.5 mm; 3 mm after 3 s)",
        {{"phi_x", 0.08}, {"phi_y", 0.08}},
        0,
        {{"theta_x", 0.1}, {"theta_y", 0.1}},
        {},
        2.5,
        {{"theta_x", 0.656}, {"theta_y", 0.656}}}},
      {"dc_motor_servo.yaml",
       {"1 rad shaft step at 0.5 s; the 12 V limit caps the speed at 1.2 rad/s, so the move takes >= 0.83 s and "
        "the RMSE is the move itself (measured 0.204 rad); settles to < 1 mrad",
        {{"theta", 0.25}},
        12.0,
        {{"theta", 1e-3}},
        {},
        3.0,
        {{"theta", 2e-3}}}},
      {"dc_motor_mat.yaml",
       {"the DC motor servo with its matrices from a .mat file: the same run as dc_motor_servo",
        {{"theta", 0.25}},
        12.0,
        {{"theta", 1e-3}},
        {},
        3.0,
        {{"theta", 2e-3}}}},
      {"drone6_euler.yaml",
       {"1 m circle at 10 s per turn, starting on it at rest: the start is the only error (measured RMSE x 3 mm, "
        "y 18 mm); z is held exactly since gravity is a pinned input the reference matches",
        {{"x", 0.01}, {"y", 0.03}, {"z", 1e-6}},
        0,
        {{"x", 0.01}, {"y", 0.01}}}},
      {"arm2_equations.yaml",
       {"0.3 rad shoulder step at 0.5 s on the nonlinear arm, planned on the linearization at the start pose: a "
        "small offset remains at the new pose (measured 1.1 mrad); the elbow is disturbed by < 12 mrad",
        {{"q1", 0.05}, {"q2", 0.01}},
        0,
        {{"q1", 0.005}, {"q2", 0.005}}}},
      {"tumbller_equations.yaml",
       {"the Tumbller written as equations on its nonlinear plant: tracks as the compiled one (x RMSE 0.011 m)",
        {{"x", 0.02}, {"theta", 0.05}},
        0,
        {{"x", 0.02}}}},
      {"drone_step.yaml",
       {"1 m step in x previewed over the 0.8 s horizon; the tilt limit of 20 deg caps the acceleration, "
        "so the RMSE over 10 s is dominated by the step itself (measured 0.108 m); settles to < 1 mm",
        {{"x", 0.13}, {"y", 1e-6}, {"z", 0.005}},
        0,
        {{"x", 0.01}, {"z", 0.005}}}},
  };
  return e;
}

}  // namespace

TEST_CASE("every shipped session replays within its stated bounds", "[sessions][replay]") {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::source_path("sessions"))) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string file = entry.path().filename().string();
    INFO("session " << file);
    ++count;
    const auto it = expectations().find(file);
    REQUIRE(it != expectations().end());
    const Session s = load_session(entry.path().string());
    const Scenario sc = build_scenario(s);
    Simulator sim(sc);
    const Trace& tr = sim.run();
    const Metrics m = compute_metrics(tr, sc.problem);
    INFO(it->second.why << "\n" << metrics_table(m));
    CHECK(m.failed_solves == 0);
    CHECK(m.fallbacks == 0);
    CHECK(m.state_violations == 0);
    CHECK(m.input_violations == 0);
    for (const auto& [state, bound] : it->second.max_rmse) {
      const auto pos = std::find(m.state_names.begin(), m.state_names.end(), state);
      REQUIRE(pos != m.state_names.end());
      CHECK(m.rmse(pos - m.state_names.begin()) < bound);
    }
    if (it->second.max_abs_u > 0) CHECK(m.max_abs_u.maxCoeff() <= it->second.max_abs_u);
    const int last = tr.steps() - 1;
    for (const auto& [state, bound] : it->second.max_final_error) {
      const auto pos = std::find(m.state_names.begin(), m.state_names.end(), state);
      REQUIRE(pos != m.state_names.end());
      const auto i = pos - m.state_names.begin();
      CHECK(std::abs(tr.x(i, last) - tr.x_ref(i, last)) < bound);
    }
    for (const auto& [state, bound] : it->second.max_estimation_rmse) {
      const auto pos = std::find(m.state_names.begin(), m.state_names.end(), state);
      REQUIRE(pos != m.state_names.end());
      CHECK(m.estimation_rmse(pos - m.state_names.begin()) < bound);
    }
    for (const auto& [state, bound] : it->second.max_error_after) {
      const auto pos = std::find(m.state_names.begin(), m.state_names.end(), state);
      REQUIRE(pos != m.state_names.end());
      const auto i = pos - m.state_names.begin();
      double worst = 0;
      for (int k = 0; k < tr.steps(); ++k)
        if (tr.t(k) >= it->second.settle_time) worst = std::max(worst, std::abs(tr.x(i, k) - tr.x_ref(i, k)));
      INFO(state << ": max |x - ref| after t = " << it->second.settle_time << " s is " << worst);
      CHECK(worst < bound);
    }
  }
  CHECK(count >= 1);
}

TEST_CASE("the Tumbller sine session tracks on the nonlinear cart-pole too", "[sessions][replay]") {
  // The MPC plans on the linearization about upright; the plant is the nonlinear cart-pole
  // (RK4). At |theta| <= 0.09 rad the model error is small: measured x RMSE 0.0109 m, as on the
  // linear plant (0.0109 m). A bound of 0.02 m fails if the plant or the linearization is wrong
  // in sign or scale (the loop then falls or chatters).
  Session s = load_session(test::source_path("sessions/tumbller_sine.yaml"));
  s.simulation.plant = "nonlinear";
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const Metrics m = compute_metrics(tr, sc.problem);
  INFO(metrics_table(m));
  CHECK(m.failed_solves == 0);
  CHECK(m.state_violations == 0);
  CHECK(m.rmse(0) < 0.02);
  CHECK(m.rmse(2) < 0.05);
  CHECK(std::abs(tr.x(0, tr.steps() - 1) - tr.x_ref(0, tr.steps() - 1)) < 0.02);
}
