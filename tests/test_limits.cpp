// Sessions that would run for hours or exhaust memory are refused when read, naming the size,
// the limit and the key; inputs R does not weight are refused; a start outside the state
// bounds is warned about.
#include <catch2/catch.hpp>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/limits.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;

namespace {

/// The Tumbller sine session with one piece of text replaced.
std::string tumbller_with(const std::string& from, const std::string& to) {
  std::string text = read_file(test::source_path("sessions/tumbller_sine.yaml"));
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

std::string refusal(const std::string& text) {
  try {
    parse_session(text, "limits.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("accepted");
  return "";
}

}  // namespace

TEST_CASE("a run's size is checked against the limits before any work", "[limits]") {
  const RunLimits& lim = run_limits();
  CHECK_THAT(
      refusal(tumbller_with("horizon: 20", "horizon: 100000")),
      Contains("controller.horizon") && Contains("500004 variables") && Contains(std::to_string(lim.max_qp_variables)));
  CHECK_THAT(refusal(tumbller_with("horizon: 20", "horizon: 2147483647")), Contains("controller.horizon"));
  CHECK_THAT(refusal(tumbller_with("dt: 0.01", "dt: 1.0e-12")),
             Contains("simulation.duration") && Contains("control steps") && Contains("controller.dt"));
  CHECK_THAT(refusal(tumbller_with("duration: 10", "duration: 1.0e+12")),
             Contains("simulation.duration") && Contains(std::to_string(lim.max_steps)));
  CHECK_THAT(refusal(tumbller_with("duration: 10", "duration: 100000")),
             Contains("simulation.duration") && Contains("MiB"));
  CHECK_THAT(refusal(tumbller_with("duration: 10", "duration: 0.001")),
             Contains("simulation.duration") && Contains("shorter than one control period"));
  CHECK_THAT(refusal(tumbller_with("seed: 1", "seed: 1\n  substeps: 1000000000")),
             Contains("simulation.substeps") && Contains(std::to_string(lim.max_substeps)));
  // Just inside the limits the session reads (nothing runs here).
  CHECK_NOTHROW(parse_session(tumbller_with("duration: 10", "duration: 1000"), "long.yaml"));
}

TEST_CASE("R must weight every input", "[limits]") {
  CHECK_THAT(refusal(tumbller_with("R: [0.1]", "R: [0]")), Contains("controller.R") && Contains("input F"));
  CHECK_THAT(refusal(tumbller_with("R: [0.1]", "R: [1.0e-300]")), Contains("controller.R") && Contains("convex"));
  CHECK_NOTHROW(parse_session(tumbller_with("R: [0.1]", "R: [1.0e-6]"), "small.yaml"));
}

TEST_CASE("a start outside the state bounds is warned about", "[limits]") {
  const Session s =
      parse_session(tumbller_with("initial_state: [0, 0, 0, 0]", "initial_state: [0, 2, 0, 0]"), "outside.yaml");
  const Scenario sc = build_scenario(s);
  bool warned = false;
  for (const std::string& w : sc.warnings) warned = warned || (w.find("x_dot = 2") != std::string::npos);
  CHECK(warned);
}
