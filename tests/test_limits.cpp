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
#include "session_text_edits.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;
using test::refusal;
using test::tumbller_with;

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

TEST_CASE("session files must be UTF-8", "[limits][encoding]") {
  const std::string text = tumbller_with("name: Tumbller sine tracking", "name: Tumbller \xC3\xA9t\xC3\xA9");
  CHECK(parse_session(text, "utf8.yaml").name == "Tumbller \xC3\xA9t\xC3\xA9");
  CHECK_NOTHROW(parse_session("\xEF\xBB\xBF" + text, "bom.yaml"));  // a UTF-8 byte-order mark is fine
  const std::string latin1 = tumbller_with("name: Tumbller sine tracking", "name: Tumbller \xE9t\xE9");
  CHECK_THAT(refusal(latin1), Contains("not UTF-8") && Contains("0xE9") && Contains("line 5, column 16") &&
                                  Contains("save it as UTF-8"));
  CHECK_THAT(refusal(std::string("\xFF\xFEv\0e\0r\0", 8)), Contains("UTF-16 (little-endian"));
  CHECK_THAT(refusal(std::string("version: 1\n\0\0", 13)), Contains("NUL byte at line 2"));
  CHECK_THAT(refusal("name: \xC0\xAF\n"), Contains("not UTF-8"));  // an overlong sequence
}

TEST_CASE("a period too long to discretize names controller.dt", "[limits]") {
  std::string text = tumbller_with("dt: 0.01", "dt: 1000000");
  text.replace(text.find("duration: 10"), 12, "duration: 10000000");  // ten periods
  const Session s = parse_session(text, "long_dt.yaml");
  CHECK_THROWS_WITH(build_scenario(s), Contains("controller.dt") && Contains("overflow") && Contains("shorten"));
}
