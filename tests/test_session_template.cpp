// Template sessions for a new robot (mpc/session/session_template.hpp): they parse and run.
#include <catch2/catch.hpp>
#include <string>
#include <utility>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session_template.hpp"
#include "mpc/sim/model_check.hpp"

using namespace mpc;

namespace {

const std::vector<std::pair<int, int>> kSizes = {{1, 1}, {2, 1}, {2, 2}, {3, 1}, {4, 2},
                                                 {5, 2}, {6, 1}, {6, 3}, {7, 3}};

/// Parses the template, checks it (no warning), runs it, and checks the run: no failed solve or
/// fallback, the first state settled on its step, the input bounds kept.
void parse_and_run(TemplateKind kind, int nx, int nu, double settled_within) {
  const std::string text = session_template(kind, nx, nu);
  const Session s = parse_session(text, "template");
  CHECK(s.model_kind == (kind == TemplateKind::linear ? "linear" : "nonlinear"));
  const Scenario sc = build_scenario(s);
  REQUIRE(sc.problem.nx() == nx);
  REQUIRE(sc.problem.nu() == nu);
  CHECK(sc.unconstrained_radius < 1.0);
  CHECK(sc.warnings.empty());
  const ModelReport report = check_model(sc);  // a start without a finding to fix first
  for (const auto& f : report.findings)
    if (f.severity == Severity::warning) FAIL_CHECK(f.message);
  const RunResult r = run_session(s);
  CHECK(r.metrics.failed_solves == 0);
  CHECK(r.metrics.fallbacks == 0);
  CHECK(r.metrics.input_violations == 0);
  const int last = r.trace.steps() - 1;
  CHECK(std::abs(r.trace.x(0, last) - r.trace.x_ref(0, last)) < settled_within);
}

}  // namespace

TEST_CASE("linear templates parse and run for several sizes", "[session-template]") {
  for (const auto& [nx, nu] : kSizes) {
    INFO(nx << " states, " << nu << " inputs");
    parse_and_run(TemplateKind::linear, nx, nu, 0.02);
  }
}

TEST_CASE("nonlinear templates parse and run for several sizes", "[session-template][nonlinear]") {
  for (const auto& [nx, nu] : kSizes) {
    INFO(nx << " states, " << nu << " inputs");
    parse_and_run(TemplateKind::nonlinear, nx, nu, 0.05);  // u_ref = 0: an offset of about R/Q
  }
}

TEST_CASE("templates explain their keys and refuse sizes out of range", "[session-template]") {
  const std::string linear = session_template(TemplateKind::linear, 3, 2);
  for (const char* key : {"kind: linear", "  A:", "  B:", "  Q:", "  QN:", "  R:", "  bounds:", "  solver:",
                          "reference:", "simulation:"}) {
    INFO(key);
    const auto at = linear.find(key);
    REQUIRE(at != std::string::npos);
    const auto end = linear.find('\n', at);
    CHECK(linear.substr(at, end - at).find(" # ") != std::string::npos);  // a comment on the key's line
  }
  const std::string nonlinear = session_template(TemplateKind::nonlinear, 3, 2);
  CHECK_THAT(nonlinear, Catch::Contains("kind: nonlinear") && Catch::Contains("dynamics:") &&
                            Catch::Contains("parameters:") && Catch::Contains("sin(theta1)"));
  CHECK_THROWS_WITH(session_template(TemplateKind::linear, 0, 1), Catch::Contains("expected 1 to 64 states, got 0"));
  CHECK_THROWS_AS(session_template(TemplateKind::nonlinear, 2, 65), InputError);
}
