// Model equations as text: the cart-pole against hand-written C++, Jacobians against central
// differences for every function, the functions with kinks, powers, the derivative texts (which
// parse back), concurrent use, and every error a user can meet with where() and message checked.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <thread>

#include "mpc/common/error.hpp"
#include "mpc/model/expression.hpp"

using namespace mpc;
using Catch::Matchers::Contains;

namespace {

// Cart-pole: cart position x [m], pole angle theta [rad] from upright, force F [N] on the cart;
// J [kg m^2] is the pole's inertia about the pivot.
const ExpressionScope kCartPole{{"x", "x_dot", "theta", "theta_dot"}, {"F"}, {"M", "m", "l", "g", "b", "J"}};

std::vector<EquationText> cart_pole_equations() {
  const std::string den = "((M+m)*J - (m*l*cos(theta))^2)";
  const std::string push = "(F - b*x_dot + m*l*sin(theta)*theta_dot^2)";
  return {{"model.dynamics.x", "x_dot"},
          {"model.dynamics.x_dot", "(J*" + push + " - m*l*cos(theta)*m*g*l*sin(theta)) / " + den},
          {"model.dynamics.theta", "theta_dot"},
          {"model.dynamics.theta_dot", "((M+m)*m*g*l*sin(theta) - m*l*cos(theta)*" + push + ") / " + den}};
}

Eigen::VectorXd cart_pole_parameters() {
  Eigen::VectorXd p(6);
  p << 0.493, 0.312, 0.4, 9.81, 0.1, 0.0515;
  return p;
}

Eigen::Vector4d cart_pole_by_hand(const Eigen::Vector4d& s, double F, const Eigen::VectorXd& p) {
  const double M = p(0), m = p(1), l = p(2), g = p(3), b = p(4), J = p(5);
  const double st = std::sin(s(2)), ct = std::cos(s(2));
  const double den = (M + m) * J - (m * l * ct) * (m * l * ct);
  const double push = F - b * s(1) + m * l * st * s(3) * s(3);
  return {s(1), (J * push - m * l * ct * m * g * l * st) / den, s(3),
          ((M + m) * m * g * l * st - m * l * ct * push) / den};
}

bool close(double a, double b, double rel) { return std::fabs(a - b) <= rel * std::max(1.0, std::fabs(b)); }

/// Central differences of f (or of g with `outputs`) in x and u.
void finite_differences(const CompiledModelEquations& eq, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                        const Eigen::VectorXd& p, bool outputs, Eigen::MatrixXd& Jx, Eigen::MatrixXd& Ju) {
  const int n = outputs ? eq.ny() : eq.nx();
  auto value = [&](const Eigen::VectorXd& xs, const Eigen::VectorXd& us) {
    Eigen::VectorXd v(n);
    if (outputs) {
      eq.outputs(xs, us, p, v);
    } else {
      eq.dynamics(xs, us, p, v);
    }
    return v;
  };
  auto differences = [&](bool wrt_input, Eigen::MatrixXd& J) {
    const Eigen::VectorXd& at = wrt_input ? u : x;
    J.resize(n, at.size());
    for (Eigen::Index j = 0; j < at.size(); ++j) {
      const double h = 1e-6 * std::max(1.0, std::fabs(at(j)));
      Eigen::VectorXd plus = at, minus = at;
      plus(j) += h;
      minus(j) -= h;
      J.col(j) = (wrt_input ? value(x, plus) - value(x, minus) : value(plus, u) - value(minus, u)) / (2 * h);
    }
  };
  differences(false, Jx);
  differences(true, Ju);
}

void check_close(const Eigen::MatrixXd& exact, const Eigen::MatrixXd& approx, double rel) {
  REQUIRE(exact.rows() == approx.rows());
  REQUIRE(exact.cols() == approx.cols());
  for (Eigen::Index i = 0; i < exact.rows(); ++i) {
    for (Eigen::Index j = 0; j < exact.cols(); ++j) {
      INFO("entry (" << i << ", " << j << "): " << exact(i, j) << " vs " << approx(i, j));
      CHECK(close(approx(i, j), exact(i, j), rel));
    }
  }
}

/// The InputError compiling `text` as the only equation of a one-state model (state x, input u,
/// parameter k) throws.
InputError error_of(const std::string& text, const ExpressionScope& scope = {{"x"}, {"u"}, {"k"}}) {
  try {
    CompiledModelEquations eq(scope, {{"model.dynamics.x", text}});
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no error for '" << text << "'");
  return InputError("", "");
}

double value_of(const std::string& text, double x, double u = 0.0, double k = 0.0) {
  CompiledModelEquations eq({{"x"}, {"u"}, {"k"}}, {{"model.dynamics.x", text}});
  Eigen::VectorXd xdot(1);
  eq.dynamics(Eigen::VectorXd::Constant(1, x), Eigen::VectorXd::Constant(1, u), Eigen::VectorXd::Constant(1, k), xdot);
  return xdot(0);
}

}  // namespace

TEST_CASE("A cart-pole written as equations matches the hand-written dynamics", "[expression]") {
  const CompiledModelEquations eq(kCartPole, cart_pole_equations());
  CHECK(eq.nx() == 4);
  CHECK(eq.nu() == 1);
  CHECK(eq.np() == 6);
  CHECK(eq.ny() == 0);
  CHECK(eq.dynamics_tape_length() > 0);
  CHECK(eq.dynamics_tape_length() <= eq.tape_length());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-3.0, 3.0);
  const Eigen::VectorXd p = cart_pole_parameters();
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector4d s(uniform(rng), uniform(rng), uniform(rng), uniform(rng));
    const double F = 5 * uniform(rng);
    Eigen::VectorXd xdot(4);
    eq.dynamics(s, Eigen::VectorXd::Constant(1, F), p, xdot);
    const Eigen::Vector4d expected = cart_pole_by_hand(s, F, p);
    for (int i = 0; i < 4; ++i) CHECK(close(xdot(i), expected(i), 1e-12));
  }
}

TEST_CASE("The cart-pole's Jacobians match central differences, in one pass with f too", "[expression]") {
  const CompiledModelEquations eq(kCartPole, cart_pole_equations());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  const Eigen::VectorXd p = cart_pole_parameters();
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd x = Eigen::Vector4d(uniform(rng), uniform(rng), uniform(rng), uniform(rng));
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 3 * uniform(rng));
    Eigen::MatrixXd A(4, 4), B(4, 1), Afd, Bfd;
    eq.jacobians(x, u, p, A, B);
    finite_differences(eq, x, u, p, false, Afd, Bfd);
    check_close(A, Afd, 1e-6);
    check_close(B, Bfd, 1e-6);
    // The structure: row 0 is d x_dot / d x_dot = 1 and nothing else.
    CHECK(A.row(0) == Eigen::RowVector4d(0, 1, 0, 0));
    Eigen::VectorXd xdot(4), xdot_alone(4);
    Eigen::MatrixXd A2(4, 4), B2(4, 1);
    eq.dynamics_and_jacobians(x, u, p, xdot, A2, B2);
    eq.dynamics(x, u, p, xdot_alone);
    CHECK(xdot == xdot_alone);
    CHECK(A2 == A);
    CHECK(B2 == B);
  }
}

TEST_CASE("Jacobians of every function match central differences", "[expression]") {
  const ExpressionScope scope{{"a", "b", "c"}, {"u", "v"}, {"k", "q"}};
  const std::vector<EquationText> f = {
      {"model.dynamics.a", "sin(a)*cos(b) + tan(0.3*c) + asin(0.5*tanh(u)) + acos(0.4*sin(b)) + k*a^3"},
      {"model.dynamics.b",
       "atan(a*v) + atan2(b, 2 + a^2) + sinh(0.5*c)*cosh(0.2*u) + exp(-a^2) + log(2 + b^2)"
       " + pow(1.5 + sin(b), c)"},
      {"model.dynamics.c",
       "sqrt(1 + c^2) + abs(a - v) + min(a, u) + max(b, v)*sign(c) + q/(1 + c^2) - a^-2"
       " + pow(2 + cos(a), 0.5) + (1 + b^2)^1.5 + 2^c + pi*u - v**3/(3 + u^2)"},
  };
  const std::vector<EquationText> g = {{"model.outputs.0", "a*b - log(3 + sin(c*u))"}, {"model.outputs.1", "v"}};
  const CompiledModelEquations eq(scope, f, g);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1.5, 1.5);
  Eigen::VectorXd p(2);
  p << 0.7, -1.3;
  int points = 0;
  while (points < 100) {
    const Eigen::VectorXd x = Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
    const Eigen::VectorXd u = Eigen::Vector2d(uniform(rng), uniform(rng));
    // Away from the kinks of abs, min, max, sign and the pole of a^-2.
    if (std::fabs(x(0) - u(1)) < 0.05 || std::fabs(x(0) - u(0)) < 0.05 || std::fabs(x(1) - u(1)) < 0.05 ||
        std::fabs(x(2)) < 0.05 || std::fabs(x(0)) < 0.2) {
      continue;
    }
    ++points;
    Eigen::MatrixXd A(3, 3), B(3, 2), Afd, Bfd, C(2, 3), D(2, 2), Cfd, Dfd;
    eq.jacobians(x, u, p, A, B);
    finite_differences(eq, x, u, p, false, Afd, Bfd);
    check_close(A, Afd, 1e-6);
    check_close(B, Bfd, 1e-6);
    eq.output_jacobians(x, u, p, C, D);
    finite_differences(eq, x, u, p, true, Cfd, Dfd);
    check_close(C, Cfd, 1e-6);
    check_close(D, Dfd, 1e-6);
    Eigen::VectorXd y(2);
    eq.outputs(x, u, p, y);
    CHECK(close(y(0), x(0) * x(1) - std::log(3 + std::sin(x(2) * u(0))), 1e-14));
    CHECK(y(1) == u(1));
  }
}

TEST_CASE("min, max, sign and abs differentiate to their one-sided slopes away from kinks", "[expression]") {
  const CompiledModelEquations eq({{"a", "b"}, {"u"}, {}}, {{"model.dynamics.a", "max(a, b) + abs(u)"},
                                                            {"model.dynamics.b", "min(a, b)*sign(u) + abs(a)"}});
  Eigen::MatrixXd A(2, 2), B(2, 1);
  const Eigen::VectorXd none(0);
  eq.jacobians(Eigen::Vector2d(1.0, 0.5), Eigen::VectorXd::Constant(1, -2.0), none, A, B);
  CHECK(A(0, 0) == 1.0);   // d max / d a, a > b
  CHECK(A(0, 1) == 0.0);   // d max / d b
  CHECK(A(1, 0) == 1.0);   // d abs(a) / d a, a > 0; d min / d a = 0
  CHECK(A(1, 1) == -1.0);  // d min / d b = 1, times sign(u) = -1
  CHECK(B(0, 0) == -1.0);  // d abs(u) / d u = sign(u)
  CHECK(B(1, 0) == 0.0);   // d sign / d u = 0
  eq.jacobians(Eigen::Vector2d(-1.0, 0.5), Eigen::VectorXd::Constant(1, 3.0), none, A, B);
  CHECK(A(0, 0) == 0.0);
  CHECK(A(0, 1) == 1.0);
  CHECK(A(1, 0) == 0.0);  // d min / d a = 1 times sign(u) = 1, plus d abs(a) / d a = -1
  CHECK(A(1, 1) == 0.0);
  CHECK(B(0, 0) == 1.0);
  // At a tie, the mean of the one-sided slopes.
  eq.jacobians(Eigen::Vector2d(0.5, 0.5), Eigen::VectorXd::Constant(1, 3.0), none, A, B);
  CHECK(A(0, 0) == 0.5);
  CHECK(A(0, 1) == 0.5);
  Eigen::VectorXd xdot(2);
  eq.dynamics(Eigen::Vector2d(-1.0, 0.5), Eigen::VectorXd::Constant(1, -3.0), none, xdot);
  CHECK(xdot(0) == 3.5);
  CHECK(xdot(1) == 2.0);
}

TEST_CASE("Powers: integer ones by multiplication, half-integer ones by sqrt, the rest by pow", "[expression]") {
  CHECK(value_of("x^3", 1.7) == Approx(1.7 * 1.7 * 1.7).epsilon(1e-15));
  CHECK(value_of("pow(x, 0.5)", 2.0) == Approx(std::sqrt(2.0)).epsilon(1e-15));
  CHECK(value_of("x^-2", 4.0) == Approx(1.0 / 16).epsilon(1e-15));
  CHECK(value_of("x^-2*u", 4.0, 3.0) == Approx(3.0 / 16).epsilon(1e-15));  // (x^-2)*u, not x^(-2*u)
  CHECK(value_of("x^1.5", 2.0) == Approx(std::pow(2.0, 1.5)).epsilon(1e-15));
  CHECK(value_of("x^(-1/2)", 4.0) == Approx(0.5).epsilon(1e-15));
  CHECK(value_of("x^0.3", 2.0) == Approx(std::pow(2.0, 0.3)).epsilon(1e-15));
  CHECK(value_of("x^k", 2.0, 0.0, 0.3) == Approx(std::pow(2.0, 0.3)).epsilon(1e-15));
  CHECK(value_of("x**2", 3.0) == 9.0);
  CHECK(value_of("2^3^2", 0.0) == 512.0);  // right-associative
  CHECK(value_of("-x^2", 3.0) == -9.0);    // -(x^2)
  CHECK(value_of("2^-x", 1.0) == 0.5);
  CHECK(value_of("1e-3*x + .5 + 2.5E+1", 1.0) == Approx(25.501).epsilon(1e-15));
  CHECK(value_of("pi", 0.0) == Approx(3.14159265358979323846).epsilon(1e-16));
  // x^3 = (x*x)*x: one fused instruction; x^8 = (x^4)^2 and x^4 = (x^2)^2 share the squares,
  // x^4*x^4 + x^4 is fused, then + x^2.
  CHECK(CompiledModelEquations({{"x"}, {}, {}}, {{"f", "x^3"}}).dynamics_tape_length() == 1);
  CHECK(CompiledModelEquations({{"x"}, {}, {}}, {{"f", "x^8 + x^4 + x^2"}}).dynamics_tape_length() == 4);
  // Derivatives of powers.
  const CompiledModelEquations eq({{"x"}, {}, {}}, {{"f", "x^3 + pow(x, 0.5) + x^-2"}});
  Eigen::MatrixXd A(1, 1), B(1, 0);
  eq.jacobians(Eigen::VectorXd::Constant(1, 2.0), Eigen::VectorXd(0), Eigen::VectorXd(0), A, B);
  CHECK(A(0, 0) == Approx(3 * 4.0 + 0.5 / std::sqrt(2.0) - 2.0 / 8).epsilon(1e-14));
}

TEST_CASE("Common subexpressions are computed once and constants folded", "[expression]") {
  // sin(theta) and cos(theta) once (one fused sincos), sqrt(2)*pi folded to one constant.
  const CompiledModelEquations eq({{"theta"}, {}, {}}, {{"f", "sin(theta)*cos(theta) + sqrt(2)*pi*sin(theta)"}});
  // sincos, c*sin, sin*cos + (c*sin) fused
  CHECK(eq.dynamics_tape_length() == 3);
  Eigen::VectorXd xdot(1);
  eq.dynamics(Eigen::VectorXd::Constant(1, 0.3), Eigen::VectorXd(0), Eigen::VectorXd(0), xdot);
  CHECK(xdot(0) == Approx(std::sin(0.3) * std::cos(0.3) + std::sqrt(2.0) * M_PI * std::sin(0.3)).epsilon(1e-15));
}

TEST_CASE("Derivative texts are in the equations' syntax and parse back", "[expression]") {
  const CompiledModelEquations pendulum(
      {{"theta", "theta_dot"}, {"tau"}, {"g", "l"}},
      {{"model.dynamics.theta", "theta_dot"}, {"model.dynamics.theta_dot", "sin(theta)*g/l + 0.312*tau^2"}});
  CHECK(pendulum.derivative_text(1, 0, false) == "cos(theta)*g/l");
  CHECK(pendulum.derivative_text(1, 1, false) == "0");
  CHECK(pendulum.derivative_text(0, 1, false) == "1");
  CHECK(pendulum.derivative_text(1, 0, true) == "0.624*tau");
  CHECK(CompiledModelEquations({{"theta"}, {}, {}}, {{"f", "sin(theta)"}}).derivative_text(0, 0, false) ==
        "cos(theta)");
  CHECK_THROWS_AS(pendulum.derivative_text(2, 0, false), InputError);
  CHECK_THROWS_AS(pendulum.derivative_text(0, 1, true), InputError);

  // Every cart-pole derivative text, compiled as an output, gives the Jacobian's entry.
  const CompiledModelEquations eq(kCartPole, cart_pole_equations());
  std::vector<EquationText> texts;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 5; ++j) {
      texts.push_back({"derivative", eq.derivative_text(i, j < 4 ? j : 0, j == 4)});
    }
  }
  const CompiledModelEquations back(kCartPole, cart_pole_equations(), texts);
  const Eigen::VectorXd x = Eigen::Vector4d(0.3, -0.2, 0.7, 1.1), u = Eigen::VectorXd::Constant(1, 0.8);
  const Eigen::VectorXd p = cart_pole_parameters();
  Eigen::MatrixXd A(4, 4), B(4, 1);
  eq.jacobians(x, u, p, A, B);
  Eigen::VectorXd y(20);
  back.outputs(x, u, p, y);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 5; ++j) {
      INFO(texts[static_cast<std::size_t>(i * 5 + j)].text);
      CHECK(close(y(i * 5 + j), j < 4 ? A(i, j) : B(i, 0), 1e-12));
    }
  }
}

namespace {

/// f, A and B at 64 points, one 4 x 6 block [f A B] per point.
std::vector<Eigen::MatrixXd> cart_pole_values(const CompiledModelEquations& eq) {
  std::vector<Eigen::MatrixXd> values;
  for (int k = 0; k < 64; ++k) {
    const Eigen::VectorXd x = Eigen::Vector4d(std::sin(k), std::cos(3 * k), 0.1 * k, -0.05 * k);
    Eigen::VectorXd xdot(4);
    Eigen::MatrixXd A(4, 4), B(4, 1), all(4, 6);
    eq.dynamics_and_jacobians(x, Eigen::VectorXd::Constant(1, 0.1 * k), cart_pole_parameters(), xdot, A, B);
    all << xdot, A, B;
    values.push_back(all);
  }
  return values;
}

}  // namespace

TEST_CASE("Changed parameters and several models taking turns evaluate right", "[expression]") {
  // What depends on p alone is kept per thread for the p last seen: changing p in place, and
  // more models taking turns than a thread keeps registers for, must not show stale values.
  std::vector<CompiledModelEquations> models;
  for (int k = 0; k < 6; ++k) models.emplace_back(kCartPole, cart_pole_equations());
  const Eigen::Vector4d s(0.3, -0.2, 0.7, 1.1);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.8);
  Eigen::VectorXd p = cart_pole_parameters();
  for (int round = 0; round < 3; ++round) {
    for (std::size_t k = 0; k < models.size(); ++k) {
      p(1) = 0.312 + 0.01 * static_cast<double>(k) + 0.1 * round;  // the pole's mass, changed in place
      Eigen::VectorXd xdot(4);
      models[k].dynamics(s, u, p, xdot);
      const Eigen::Vector4d expected = cart_pole_by_hand(s, 0.8, p);
      for (int i = 0; i < 4; ++i) CHECK(close(xdot(i), expected(i), 1e-12));
    }
  }
}

TEST_CASE("Every compilation of a model computes the same bits", "[expression]") {
  // GiNaC orders terms by its symbols' creation serials, which the models compiled in between
  // move on; the tape's order (and so its rounding) must not follow.
  const auto first = cart_pole_values(CompiledModelEquations(kCartPole, cart_pole_equations()));
  for (int k = 0; k < 8; ++k) {
    for (int j = 0; j <= k; ++j) {
      const std::string a = std::string(j + 1, 'a');  // a, aa, aaa, ...
      CompiledModelEquations other({{a, "b"}, {}, {"c"}}, {{"a", a + "*c"}, {"b", a + "*b"}});
    }
    CHECK(cart_pole_values(CompiledModelEquations(kCartPole, cart_pole_equations())) == first);
  }
}

TEST_CASE("One object evaluates from many threads, and models compile concurrently", "[expression]") {
  const CompiledModelEquations eq(kCartPole, cart_pole_equations());
  const auto serial = cart_pole_values(eq);
  std::vector<int> shared_agrees(4, 0), own_agrees(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      const CompiledModelEquations own(kCartPole, cart_pole_equations());
      own_agrees[static_cast<std::size_t>(t)] = cart_pole_values(own) == serial;
      bool agrees = true;
      for (int rep = 0; rep < 20; ++rep) agrees = agrees && cart_pole_values(eq) == serial;
      shared_agrees[static_cast<std::size_t>(t)] = agrees;
    });
  }
  for (auto& t : threads) t.join();
  for (int t = 0; t < 4; ++t) {
    CHECK(shared_agrees[static_cast<std::size_t>(t)] == 1);
    CHECK(own_agrees[static_cast<std::size_t>(t)] == 1);
  }
}

TEST_CASE("A syntax error names the line, column and token and shows a caret", "[expression][errors]") {
  const InputError e = error_of("sin(x) * (u + )");
  CHECK(e.where() == "model.dynamics.x");
  CHECK_THAT(e.what(), Contains("syntax error at column 15 near ')': expected a number, a name or '('"));
  CHECK_THAT(e.what(), Contains("\n  sin(x) * (u + )\n                ^"));
  CHECK_THAT(error_of("x +").what(), Contains("syntax error at column 4 near the end"));
  CHECK_THAT(error_of("").what(), Contains("the equation is empty"));
  CHECK_THAT(error_of("(x + u").what(), Contains("expected ')' to close the '(' at column 1"));
  CHECK_THAT(error_of("x + u)").what(), Contains("column 6 near ')': this ')' closes no '('"));
  CHECK_THAT(error_of("3x").what(), Contains("column 2 near 'x'"));
  CHECK_THAT(error_of("3x").what(), Contains("write a product with '*'"));
  CHECK_THAT(error_of("x $ u").what(), Contains("column 3 near '$': unexpected character '$'"));
  CHECK_THAT(error_of("x + θ").what(), Contains("unexpected character 'θ'; names are ASCII letters"));
  CHECK_THAT(error_of("atan2(x u)").what(), Contains("expected ',' or ')' in the arguments of atan2"));
  CHECK_THAT(error_of("x +\n  * u").what(), Contains("syntax error at line 2, column 3 near '*'"));
  CHECK_THAT(error_of("x +\n  * u").what(), Contains("\n    * u\n    ^"));
}

TEST_CASE("An unknown symbol lists the scope and suggests the closest name", "[expression][errors]") {
  std::vector<EquationText> f = cart_pole_equations();
  f[3].text = "sin(thta)*g/l";
  try {
    CompiledModelEquations eq(kCartPole, f);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.where() == "model.dynamics.theta_dot");
    CHECK_THAT(e.what(), Contains("unknown symbol 'thta' at column 5 (did you mean 'theta'?)"));
    CHECK_THAT(e.what(), Contains("in scope: states x, x_dot, theta, theta_dot; inputs F; parameters M, m, l, g, b, J;"
                                  " constant pi; functions sin, cos, tan, asin,"));
  }
  CHECK_THAT(error_of("sin").what(), Contains("'sin' is a function at column 1: call it as sin(a)"));
}

TEST_CASE("An unknown function, a symbol called as one and a wrong argument count are named", "[expression][errors]") {
  const InputError unknown = error_of("2*sine(x)");
  CHECK(unknown.where() == "model.dynamics.x");
  CHECK_THAT(unknown.what(),
             Contains("unknown function 'sine' at column 3 (did you mean 'sin'?); functions: sin, cos,"));
  CHECK_THAT(error_of("k(x + 1)").what(),
             Contains("'k' is a parameter, not a function at column 1; write a product with '*'"));
  CHECK_THAT(error_of("pi(x)").what(), Contains("'pi' is a constant, not a function"));
  const InputError arity = error_of("atan2(x)");
  CHECK(arity.where() == "model.dynamics.x");
  CHECK_THAT(arity.what(), Contains("atan2 takes 2 arguments, got 1 at column 1: atan2(y, x)"));
  CHECK_THAT(error_of("sin(x, u)").what(), Contains("sin takes 1 argument, got 2"));
  CHECK_THAT(error_of("max()").what(), Contains("max takes 2 arguments, got 0"));
}

TEST_CASE("Names used twice, clashing with a function or constant, or malformed are refused", "[expression][errors]") {
  const InputError twice = error_of("x", {{"x"}, {"u"}, {"x"}});
  CHECK(twice.where() == "model.parameters");
  CHECK_THAT(twice.what(),
             Contains("'x' is already a state; a name may appear once across states, inputs and parameters"));
  CHECK(error_of("x", {{"x"}, {"x"}, {}}).where() == "model.inputs");
  const InputError function = error_of("x", {{"x"}, {}, {"sin"}});
  CHECK(function.where() == "model.parameters");
  CHECK_THAT(function.what(), Contains("'sin' is a function name"));
  CHECK_THAT(error_of("x", {{"x", "pi"}, {}, {}}).what(), Contains("'pi' is the constant pi"));
  CHECK_THAT(error_of("x", {{"x", "2x"}, {}, {}}).what(), Contains("'2x' is not a name"));
  ExpressionScope keyed{{"x"}, {}, {"x"}};
  keyed.key = "plant";
  CHECK(error_of("x", keyed).where() == "plant.parameters");
}

TEST_CASE("A wrong number of equations, bad constants and wrong argument sizes are refused", "[expression][errors]") {
  try {
    CompiledModelEquations eq(kCartPole, {{"model.dynamics.x", "x_dot"}});
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.where() == "model.dynamics");
    CHECK_THAT(e.what(), Contains("expected 4 equations, one per state (x, x_dot, theta, theta_dot), got 1"));
  }
  CHECK_THROWS_AS(CompiledModelEquations({{}, {}, {}}, {}), InputError);
  const InputError zero = error_of("x + 1/(2 - 2)");
  CHECK(zero.where() == "model.dynamics.x");
  CHECK_THAT(zero.what(), Contains("cannot evaluate the '/' at column 6"));
  CHECK_THAT(error_of("x + log(0)").what(), Contains("cannot evaluate the 'log'"));
  CHECK_THAT(error_of("x + sqrt(-1)").what(), Contains("complex number"));
  CHECK_THAT(error_of("x + 1e500").what(), Contains("out of range"));
  CHECK_THAT(error_of("x + exp(1000)").what(), Contains("evaluates to inf"));

  const CompiledModelEquations eq(kCartPole, cart_pole_equations());
  Eigen::VectorXd xdot(4);
  const Eigen::VectorXd p = cart_pole_parameters();
  try {
    eq.dynamics(Eigen::Vector3d::Zero(), Eigen::VectorXd::Zero(1), p, xdot);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.where() == "x");
    CHECK_THAT(e.what(), Contains("expected 4 entries, got 3"));
  }
  Eigen::MatrixXd A(4, 3), B(4, 1);
  CHECK_THROWS_WITH(eq.jacobians(Eigen::Vector4d::Zero(), Eigen::VectorXd::Zero(1), p, A, B),
                    Contains("A: expected 4 x 4, got 4 x 3"));
}

TEST_CASE("The function list names every function equations may call", "[expression]") {
  const auto& names = expression_functions();
  for (const char* f : {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log",
                        "sqrt", "abs", "pow", "min", "max", "sign"}) {
    CHECK(std::find(names.begin(), names.end(), f) != names.end());
  }
  CHECK(expression_usage().size() == names.size());
}
