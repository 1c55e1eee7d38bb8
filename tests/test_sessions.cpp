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
