// What a session is refused or warned for before it runs, with the exact message: a file too
// large or with too many values for the YAML tree, a quote never closed, nesting past the
// parser's depth, weights and values past double precision's range, weights or bounds too far
// apart, an input fixed by its bounds. And user text quoted in messages is made safe.
#include <catch2/catch.hpp>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/text.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/limits.hpp"
#include "mpc/session/session.hpp"
#include "session_text_edits.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using test::refusal;
using test::tumbller_with;

namespace {

/// The warnings a scenario is built with that contain `part`.
std::vector<std::string> warnings_with(const std::string& text, const std::string& part) {
  const Scenario sc = build_scenario(parse_session(text, "s.yaml"));
  std::vector<std::string> out;
  for (const std::string& w : sc.warnings)
    if (w.find(part) != std::string::npos) out.push_back(w);
  return out;
}

}  // namespace

TEST_CASE("a session file too large or with too many values is refused before it is parsed", "[limits][checks]") {
  const RunLimits& lim = run_limits();
  const std::string big = "version: 1\n# " + std::string(lim.max_session_bytes, 'c') + "\n";
  CHECK(refusal(big) == "s.yaml: the file is " + std::to_string(big.size()) +
                            " bytes; session files are limited to 4 MiB (put large matrices in .mtx, .csv or .mat "
                            "files beside it)");
  std::string many = "Q: [";
  for (long long i = 0; i < lim.max_session_values; ++i) many += "1,";
  const std::string text = tumbller_with("Q: [1000, 0.1, 3, 0.1]", many + "1]");
  CHECK(refusal(text).starts_with("s.yaml: the file holds about 10001"));
  CHECK(
      refusal(text).ends_with(" list entries; the limit is 100000 (put large matrices in .mtx, .csv or .mat files "
                              "beside it)"));
  // Commas in comments do not count: a long commented list reads.
  std::string commented = "# ";
  for (long long i = 0; i < lim.max_session_values; ++i) commented += "1,";
  CHECK_NOTHROW(parse_session(tumbller_with("version: 1", commented + "\nversion: 1"), "s.yaml"));
}

TEST_CASE("a quote never closed is reported at the line it opens on", "[checks]") {
  // The parser itself accepts the open quote: the name swallows every key after it.
  CHECK(refusal(tumbller_with("name: Tumbller sine tracking", "name: \"Tumbller sine tracking")) ==
        "s.yaml: YAML syntax error at line 5, column 7: the double quote opened here is never closed; add the "
        "closing quote");
  CHECK(refusal(tumbller_with("  horizon: 20", "  'horizon: 20")) ==
        "s.yaml: YAML syntax error at line 11, column 3: the single quote opened here is never closed; add the "
        "closing quote");
  // Closed quotes, escaped quotes and quotes over several lines read.
  CHECK(parse_session(tumbller_with("name: Tumbller sine tracking", "name: \"Tumbller \\\"sine\\\"\n  tracking\""),
                      "s.yaml")
            .name == "Tumbller \"sine\" tracking");
  CHECK(parse_session(tumbller_with("name: Tumbller sine tracking", "name: 'Tumbller''s sine'"), "s.yaml").name ==
        "Tumbller's sine");
}

TEST_CASE("nesting past the parser's depth names the place and the likely cause", "[checks]") {
  const std::string deep = "version: 1\nmodel: " + std::string(5000, '[') + std::string(5000, ']') + "\n";
  const std::string msg = refusal(deep);
  CHECK(msg.starts_with("s.yaml: YAML nesting too deep (past the parser's limit) at line 2, column "));
  CHECK(msg.ends_with("; a session nests a few levels: look for unbalanced [ ] or { } brackets"));
}

TEST_CASE("weights and values past double precision's range are refused", "[limits][checks]") {
  CHECK(refusal(tumbller_with("Q: [1000,", "Q: [1.0e+308,")) ==
        "controller.Q[0]: 1e+308 is above the largest weight a double-precision QP can hold (1e+16); scale all the "
        "weights down by the same factor (s.yaml, line 12, column 7)");
  CHECK(refusal(tumbller_with("amplitude: 0.3", "amplitude: 1.0e+300")) ==
        "reference.amplitude: 1e+300 (reference parameter amplitude) is beyond what a closed loop can reach or its "
        "cost can hold (|value| <= 1e+15); check the units (s.yaml, line 31, column 14)");
  CHECK(refusal(tumbller_with("initial_state: [0, 0, 0, 0]", "initial_state: [0, 0, 1.0e+300, 0]")) ==
        "simulation.initial_state[2]: 1e+300 (state theta) is beyond what a closed loop can reach or its cost can "
        "hold (|value| <= 1e+15); check the units (s.yaml, line 38, column 25)");
  CHECK(refusal(tumbller_with("R: [0.1]", "R: [1.0e-300]")) ==
        "controller.R: is effectively zero (1e-300): the QP must be strictly convex in the inputs, so give every "
        "input a weight > 0 (input F has none) (s.yaml, line 14, column 6)");
  // The largest allowed weight and value read.
  CHECK_NOTHROW(parse_session(tumbller_with("Q: [1000,", "Q: [1.0e+16,"), "s.yaml"));
  CHECK_THROWS(parse_session(tumbller_with("Q: [1000,", "Q: [1.0e+17,"), "s.yaml"));
  CHECK_NOTHROW(parse_session(tumbller_with("amplitude: 0.3", "amplitude: 1.0e+15"), "s.yaml"));
}

TEST_CASE("weights or bounds too far apart for double precision are warned about", "[checks]") {
  const auto w = warnings_with(tumbller_with("R: [0.1]", "R: [1.0e-14]"), "the weights");
  REQUIRE(w.size() == 1);
  CHECK(w[0] ==
        "the weights controller.R[0] (F) = 1e-14 and controller.QN[0] (x) = 10000 are 1.0e+18 apart, beyond the "
        "1e+12 double precision resolves in a solve: expect inaccurate or failed solves; bring them closer (or "
        "rescale the units of the states and inputs)");
  const auto b = warnings_with(tumbller_with("state_max: [.inf, 1,", "state_max: [.inf, 1.0e-12,"), "the bounds");
  REQUIRE(b.size() == 1);
  CHECK(
      b[0].starts_with("the bounds controller.bounds.state_max[1] (x_dot) = 1e-12 and "
                       "controller.bounds.state_min[2] (theta) = -1.5708 are 1.6e+12 apart"));
  // The shipped tuning is inside both ratios; bounds of 1e20 and more are infinite, not a ratio.
  CHECK(warnings_with(read_file(test::source_path("sessions/tumbller_sine.yaml")), "apart").empty());
  CHECK(warnings_with(tumbller_with("state_max: [.inf,", "state_max: [1.0e+20,"), "apart").empty());
}

TEST_CASE("an input fixed by its bounds is warned about", "[checks]") {
  const std::string text =
      tumbller_with("    input_min: [-1]\n    input_max: [1]", "    input_min: [0]\n    input_max: [0]");
  const auto w = warnings_with(text, "fixed");
  REQUIRE(w.size() == 1);
  CHECK(w[0] ==
        "controller.bounds: input F is fixed at 0 (input_min[0] = input_max[0]): the controller cannot act through "
        "it; widen its bounds or remove it from the model");
}

TEST_CASE("user text in a message cannot act on a terminal or flood it", "[checks]") {
  CHECK(printable_excerpt("\x1b[31mred") == "\\x1B[31mred");
  CHECK(printable_excerpt(std::string(100, 'a'), 10) == "aaaaaaaaaa... (100 bytes)");
  CHECK(printable_excerpt("\xC3\xA9\xC3\xA9", 3) == "\xC3\xA9... (4 bytes)");  // not cut inside a character
  CHECK(terminal_safe("line one\n\tline two\r\x07") == "line one\n\tline two\\x0D\\x07");
  CHECK(terminal_safe(std::string(20, 'm'), 8) == "mmmmmmmm ... (message cut: 20 bytes)");
  // An unknown key with an escape sequence in it is quoted escaped.
  CHECK(refusal(tumbller_with("version: 1", "version: 1\n\x1b[2Jwipe: 1")).starts_with("\\x1B[2Jwipe: unknown key"));
  // A long scalar where a mapping belongs is cut in the message.
  const std::string msg = refusal(std::string(100000, 'a') + "\n");
  CHECK(msg.size() < 400);
  CHECK(msg.find("... (100000 bytes)") != std::string::npos);
}
