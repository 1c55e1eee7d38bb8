// QN: dare — the terminal weight is the stabilizing solution of the discrete algebraic Riccati
// equation of the MPC's model with Q and R, so the unconstrained MPC equals the infinite-horizon
// LQR at any horizon: the Tumbller at N = 10, which diverges with QN = Q, is stable with it.
#include <catch2/catch.hpp>
#include <string>

#include "mpc/common/io.hpp"
#include "mpc/linalg/riccati_equations.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/metrics.hpp"
#include "mpc/sim/simulator.hpp"
#include "session_text_edits.hpp"
#include "test_helpers.hpp"

using namespace mpc;

namespace {

std::string diverging_with(const std::string& qn) {
  std::string text = read_file(test::source_path("tests/data/diverging_qn_q.yaml"));
  const std::string from = "QN: [1000, 0.1, 3, 0.1]";
  REQUIRE(text.find(from) != std::string::npos);
  return text.replace(text.find(from), from.size(), qn);
}

}  // namespace

TEST_CASE("QN: dare solves the Riccati equation of the MPC's model", "[dare][session]") {
  const Session s = parse_session(diverging_with("QN: dare"), "dare.yaml");
  CHECK(s.controller.QN_dare);
  CHECK(s.controller.QN.size() == 0);
  const Scenario sc = build_scenario(s);
  const MpcProblem& p = sc.problem;
  const Eigen::MatrixXd& X = p.QN;
  const Eigen::MatrixXd &A = p.model.A, &B = p.model.B;
  REQUIRE(X.rows() == 4);
  // The equation itself: X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q.
  const Eigen::MatrixXd S = p.R + B.transpose() * X * B;
  const Eigen::MatrixXd residual =
      A.transpose() * X * A - A.transpose() * X * B * S.ldlt().solve(B.transpose() * X * A) + p.Q - X;
  CHECK(residual.norm() <= 1e-9 * X.norm());
  CHECK((X - X.transpose()).norm() == 0.0);
  // Stabilizing: A − BK has spectral radius below 1, and the receding-horizon gain over any N
  // equals K (X is the recursion's fixed point), so the unconstrained loop is the LQR's.
  const Eigen::MatrixXd K = S.ldlt().solve(B.transpose() * X * A);
  CHECK((A - B * K).eigenvalues().cwiseAbs().maxCoeff() < 1.0);
  for (int N : {1, 10, 40}) CHECK((finite_horizon_lqr_gain(A, B, p.Q, p.R, X, N) - K).norm() <= 1e-8 * K.norm());
  CHECK(sc.unconstrained_radius < 1.0);
}

TEST_CASE("the Tumbller at N = 10 diverges with QN = Q and tracks with QN: dare", "[dare][outcome]") {
  const Scenario with_q = build_scenario(parse_session(diverging_with("QN: [1000, 0.1, 3, 0.1]"), "q.yaml"));
  CHECK(with_q.unconstrained_radius > 1.0);
  const Scenario with_dare = build_scenario(parse_session(diverging_with("QN: dare"), "dare.yaml"));
  Simulator sim(with_dare);
  const Metrics m = compute_metrics(sim.run(), with_dare.problem);
  CHECK(m.failures.empty());
  CHECK(m.rmse(0) < 0.05);  // the cart follows the 0.3 m sine
}

TEST_CASE("QN: dare is written back as dare", "[dare][session]") {
  const Session s = parse_session(diverging_with("QN: dare"), "dare.yaml");
  const std::string yaml = session_to_yaml(s);
  CHECK(yaml.find("\n  QN: dare\n") != std::string::npos);
  CHECK(parse_session(yaml, "again.yaml").controller.QN_dare);
}

TEST_CASE("QN: dare on a model with an unstable mode no input reaches is refused", "[dare][session]") {
  const std::string text =
      "version: 1\nname: unreachable\nmodel:\n  kind: linear\n  time: discrete\n  dt: 0.1\n"
      "  A: [[1.5, 0], [0, 0.5]]\n  B: [[0], [1]]\n"
      "controller: {dt: 0.1, horizon: 10, Q: [1, 1], QN: dare, R: [1]}\n"
      "reference: {kind: constant}\nsimulation: {duration: 1, plant: linear}\n";
  CHECK_THROWS_WITH(build_scenario(parse_session(text, "u.yaml")),
                    Catch::Matchers::StartsWith("controller.QN: dare: the Riccati equation of the model with Q and R "
                                                "has no stabilizing solution after ") &&
                        Catch::Matchers::EndsWith(" iterations (an unstable mode no input reaches, or one Q does not "
                                                  "see); give QN as weights"));
}
