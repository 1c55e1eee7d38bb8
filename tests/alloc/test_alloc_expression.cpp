// Compiled model equations evaluate without allocating after a thread's first call on a tape: a
// small tape, a large one (over a thousand registers), parameters that change, and two models
// taking turns.
#include <catch2/catch.hpp>
#include <string>

#include "alloc_counter.hpp"
#include "mpc/model/expression.hpp"

namespace {

/// Counts the allocations of every evaluation after one warm-up call of each.
void check_no_allocation(const mpc::CompiledModelEquations& eq, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                         const Eigen::VectorXd& p) {
  Eigen::VectorXd xdot(eq.nx()), y(eq.ny());
  Eigen::MatrixXd A(eq.nx(), eq.nx()), B(eq.nx(), eq.nu()), C(eq.ny(), eq.nx()), D(eq.ny(), eq.nu());
  eq.dynamics(x, u, p, xdot);
  eq.jacobians(x, u, p, A, B);
  eq.dynamics_and_jacobians(x, u, p, xdot, A, B);
  eq.outputs(x, u, p, y);
  eq.output_jacobians(x, u, p, C, D);
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    for (int k = 0; k < 10; ++k) {
      eq.dynamics(x, u, p, xdot);
      eq.jacobians(x, u, p, A, B);
      eq.dynamics_and_jacobians(x, u, p, xdot, A, B);
      eq.outputs(x, u, p, y);
      eq.output_jacobians(x, u, p, C, D);
    }
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(xdot.allFinite());
  CHECK(A.allFinite());
}

}  // namespace

TEST_CASE("A cart-pole's equations evaluate without allocating", "[alloc][expression]") {
  const std::string den = "((M+m)*J - (m*l*cos(theta))^2)";
  const std::string push = "(F - b*x_dot + m*l*sin(theta)*theta_dot^2)";
  const mpc::CompiledModelEquations eq(
      {{"x", "x_dot", "theta", "theta_dot"}, {"F"}, {"M", "m", "l", "g", "b", "J"}},
      {{"x", "x_dot"},
       {"x_dot", "(J*" + push + " - m*l*cos(theta)*m*g*l*sin(theta)) / " + den},
       {"theta", "theta_dot"},
       {"theta_dot", "((M+m)*m*g*l*sin(theta) - m*l*cos(theta)*" + push + ") / " + den}},
      {{"y0", "x + l*sin(theta)"}, {"y1", "F*theta"}});
  Eigen::VectorXd p(6);
  p << 0.493, 0.312, 0.4, 9.81, 0.1, 0.0515;
  check_no_allocation(eq, Eigen::Vector4d(0.1, -0.2, 0.3, 0.4), Eigen::VectorXd::Constant(1, 0.5), p);
}

TEST_CASE("A large tape evaluates without allocating", "[alloc][expression]") {
  // 12 states, each equation 12 sines of other states: over a thousand registers with the Jacobians.
  const int n = 12;
  auto state = [](int i) { return std::string("x").append(std::to_string(i)); };
  mpc::ExpressionScope scope;
  for (int i = 0; i < n; ++i) scope.states.push_back(state(i));
  scope.inputs = {"u"};
  scope.parameters = {"k"};
  std::vector<mpc::EquationText> f;
  for (int i = 0; i < n; ++i) {
    std::string text = "u*k";
    for (int j = 0; j < n; ++j) {
      text.append(" + sin(").append(std::to_string(j + 1)).append("*").append(state(i));
      text.append(" - ").append(state(j)).append(")^2");
    }
    f.push_back({state(i), text});
  }
  const mpc::CompiledModelEquations eq(scope, f);
  REQUIRE(eq.tape_length() > 600);
  check_no_allocation(eq, Eigen::VectorXd::LinSpaced(n, -1.0, 1.0), Eigen::VectorXd::Constant(1, 0.5),
                      Eigen::VectorXd::Constant(1, 2.0));
}

TEST_CASE("Changing parameters and two models taking turns allocate nothing", "[alloc][expression]") {
  const mpc::ExpressionScope scope{{"theta", "omega"}, {"tau"}, {"g", "l"}};
  const mpc::CompiledModelEquations a(scope, {{"theta", "omega"}, {"omega", "-g/l*sin(theta) + tau"}});
  const mpc::CompiledModelEquations b(scope, {{"theta", "omega"}, {"omega", "-g/l*theta + tau - 0.1*omega"}});
  const Eigen::Vector2d x(0.1, 0.2);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.3);
  Eigen::Vector2d p(9.81, 0.5);
  Eigen::VectorXd xdot(2);
  Eigen::MatrixXd A(2, 2), B(2, 1);
  a.dynamics_and_jacobians(x, u, p, xdot, A, B);
  b.dynamics_and_jacobians(x, u, p, xdot, A, B);
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    for (int k = 0; k < 10; ++k) {
      p(1) = 0.5 + 0.01 * k;
      a.dynamics_and_jacobians(x, u, p, xdot, A, B);
      b.dynamics_and_jacobians(x, u, p, xdot, A, B);
    }
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(A(1, 0) == Approx(-9.81 / 0.59));
}
