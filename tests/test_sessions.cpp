// Every shipped session replays from its YAML file with asserted metrics. A session without
// an entry here fails the test, so a new session must state its bounds and why.
#include <catch2/catch.hpp>
#include <algorithm>
#include <filesystem>
#include <map>

#include "mpc/scenario.hpp"
#include "mpc/session.hpp"
#include "test_helpers.hpp"

using namespace mpc;

namespace {

struct Expectation {
  std::string why;
  std::map<std::string, double> max_rmse;  ///< state name -> bound
  double max_abs_u = 0;                   ///< bound on every input's |u| (0 = from the session's bounds)
  std::map<std::string, double> max_final_error;  ///< state name -> bound on |x − ref| at the last step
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
  }
  CHECK(count >= 1);
}
