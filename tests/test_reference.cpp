// Reference signals and the sampled window the controller sees.
#include <catch2/catch.hpp>
#include <cmath>

#include "mpc/error.hpp"
#include "mpc/reference.hpp"

using namespace mpc;

namespace {
const std::vector<std::string> kStates = {"x", "x_dot", "theta", "theta_dot"};
}

TEST_CASE("sine reference drives one state and holds the others at base", "[reference]") {
  ReferenceConfig c;
  c.kind = "sine";
  c.state = "x";
  c.params = {{"amplitude", 0.3}, {"omega", 0.8}, {"phase", 0.1}};
  c.base = {9, 1, 2, 3};
  const auto ref = make_reference(c, kStates, 1);
  Eigen::VectorXd r(4);
  ref->state(1.7, r);
  CHECK(r(0) == Approx(9 + 0.3 * std::sin(0.8 * 1.7 + 0.1)));  // offset defaults to base
  CHECK(r(1) == 1);
  CHECK(r(3) == 3);
  Eigen::MatrixXd X(4, 21), U(1, 20);
  sample_window(*ref, 0.5, 0.01, X, U);
  for (int k = 0; k <= 20; ++k) CHECK(X(0, k) == Approx(9 + 0.3 * std::sin(0.8 * (0.5 + 0.01 * k) + 0.1)));
  CHECK(U.norm() == 0.0);
}

TEST_CASE("step reference switches at its time", "[reference]") {
  ReferenceConfig c;
  c.kind = "step";
  c.state = "theta";
  c.params = {{"size", 2.0}, {"time", 1.0}};
  const auto ref = make_reference(c, kStates, 1);
  Eigen::VectorXd r(4);
  ref->state(0.999, r);
  CHECK(r(2) == 0.0);
  ref->state(1.0, r);
  CHECK(r(2) == 2.0);
}

TEST_CASE("reference errors name the key", "[reference][bad-input]") {
  ReferenceConfig c;
  c.kind = "spiral-of-doom";
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.kind") && Catch::Contains("sine"));
  c.kind = "sine";
  c.state = "x";
  c.params = {{"amplitude", 1}};
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.omega") && Catch::Contains("required"));
  c.params = {{"amplitude", 1}, {"omega", 1}, {"frequency", 3}};
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.frequency"));
  c.params = {{"amplitude", 1}, {"omega", 1}};
  c.state = "y";
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.state") && Catch::Contains("x_dot"));
  c.state = "x";
  c.base = {1, 2};
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.base") && Catch::Contains("expected 4"));
  c.base.clear();
  c.params["omega"] = std::nan("");
  CHECK_THROWS_AS(make_reference(c, kStates, 1), InputError);
}

TEST_CASE("ramp, square and sawtooth references", "[reference]") {
  Eigen::VectorXd r(4);
  ReferenceConfig c;
  c.state = "x";
  c.kind = "ramp";
  c.params = {{"slope", 0.1}, {"time", 1.0}, {"final", 0.25}};
  auto ref = make_reference(c, kStates, 1);
  ref->state(0.5, r);
  CHECK(r(0) == 0.0);
  ref->state(2.0, r);
  CHECK(r(0) == Approx(0.1));
  ref->state(10.0, r);
  CHECK(r(0) == Approx(0.25));  // held at final
  c.kind = "square";
  c.params = {{"amplitude", 2}, {"period", 4}};
  ref = make_reference(c, kStates, 1);
  ref->state(1.0, r);
  CHECK(r(0) == 2);
  ref->state(3.0, r);
  CHECK(r(0) == -2);
  c.kind = "sawtooth";
  ref = make_reference(c, kStates, 1);
  ref->state(0.0, r);
  CHECK(r(0) == Approx(-2));
  ref->state(3.0, r);
  CHECK(r(0) == Approx(1));
  c.params["period"] = 0;
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.period"));
}
