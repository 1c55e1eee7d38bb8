// Discretization: zero-order hold, forward Euler, Tustin and first-order hold against closed forms,
// their formulas, transfer functions and fine-step simulations; the method names.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>

#include "mpc/common/error.hpp"
#include "mpc/model/linear_model.hpp"

using namespace mpc;

namespace {

/// x' = −a x + b u + c, y = x.
ContinuousModel first_order_lag(double a, double b, double c) {
  ContinuousModel m;
  m.A = Eigen::MatrixXd::Constant(1, 1, -a);
  m.B = Eigen::MatrixXd::Constant(1, 1, b);
  m.c = Eigen::VectorXd::Constant(1, c);
  return m;
}

/// Position and velocity driven by a force: x' = [[0, 1], [0, 0]] x + [0; 1] u.
ContinuousModel double_integrator() {
  ContinuousModel m;
  m.A = Eigen::MatrixXd::Zero(2, 2);
  m.A(0, 1) = 1;
  m.B = Eigen::MatrixXd::Zero(2, 1);
  m.B(1, 0) = 1;
  return m;
}

/// A stable, lightly damped three-state model with two inputs, an affine term and two outputs.
ContinuousModel three_state_model() {
  ContinuousModel m;
  m.A = Eigen::MatrixXd(3, 3);
  m.A << 0, 1, 0, -4, -0.5, 1, 0.2, 0, -1;
  m.B = Eigen::MatrixXd(3, 2);
  m.B << 0, 1, 1, 0, 0.5, -1;
  m.c = Eigen::Vector3d(0.1, -0.2, 0.3);
  m.C = Eigen::MatrixXd(2, 3);
  m.C << 1, 0, 0, 0, 0.5, -1;
  m.D = Eigen::MatrixXd(2, 2);
  m.D << 0, 0, 0.25, 0;
  return m;
}

/// The message of the InputError `f` throws ("" if it throws none), and its where() in `where`.
template <class F>
std::string error_of(F&& f, std::string* where = nullptr) {
  try {
    f();
  } catch (const InputError& e) {
    if (where) *where = e.where();
    return e.what();
  }
  return "";
}

/// One RK4 step of length h of x' = A x + B u(t) + c with u(t) = u0 + (u1 − u0) t/T on [t0, t0 + h].
Eigen::VectorXd rk4_step(const ContinuousModel& m, const Eigen::VectorXd& x, const Eigen::VectorXd& u0,
                         const Eigen::VectorXd& u1, double t0, double h, double T) {
  const Eigen::VectorXd c = m.c.size() ? m.c : Eigen::VectorXd::Zero(m.nx());
  auto f = [&](const Eigen::VectorXd& s, double t) -> Eigen::VectorXd {
    return m.A * s + m.B * (u0 + (u1 - u0) * (t / T)) + c;
  };
  const Eigen::VectorXd k1 = f(x, t0), k2 = f(x + h / 2 * k1, t0 + h / 2), k3 = f(x + h / 2 * k2, t0 + h / 2),
                        k4 = f(x + h * k3, t0 + h);
  return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

}  // namespace

TEST_CASE("ZOH of a double integrator matches the closed form", "[model][discretization][zoh]") {
  const double dt = 0.37;
  const LinearModel d = discretize_zoh(double_integrator(), dt);
  Eigen::Matrix2d Ad;
  Ad << 1, dt, 0, 1;
  Eigen::Vector2d Bd(dt * dt / 2, dt);
  CHECK((d.A - Ad).norm() < 1e-13);
  CHECK((d.B - Bd).norm() < 1e-13);
  CHECK(d.c.norm() == 0.0);
  CHECK(d.dt == dt);
  CHECK(d.state_names.size() == 2);
}

TEST_CASE("ZOH of a first-order lag with an affine term matches the closed form", "[model][discretization][zoh]") {
  // x' = −a x + b u + c  →  Ad = e^{−a dt}, Bd = (b/a)(1 − e^{−a dt}), cd = (c/a)(1 − e^{−a dt}).
  const double a = 2.5, b = 0.7, c = 0.3, dt = 0.1;
  const LinearModel d = discretize_zoh(first_order_lag(a, b, c), dt);
  const double e = std::exp(-a * dt);
  CHECK(d.A(0, 0) == Approx(e).epsilon(1e-14));
  CHECK(d.B(0, 0) == Approx(b / a * (1 - e)).epsilon(1e-13));
  CHECK(d.c(0) == Approx(c / a * (1 - e)).epsilon(1e-13));
}

TEST_CASE("ZOH approaches Euler as dt shrinks, with O(dt^2) difference", "[model][discretization][zoh]") {
  const ContinuousModel m = three_state_model();
  double prev = 0;
  for (double dt : {1e-2, 5e-3, 2.5e-3}) {
    const LinearModel z = discretize_zoh(m, dt), e = discretize_euler(m, dt);
    const double diff = (z.A - e.A).norm() + (z.B - e.B).norm() + (z.c - e.c).norm();
    CHECK(diff < 10 * dt * dt);
    if (prev > 0) CHECK(diff / prev == Approx(0.25).margin(0.03));  // halving dt quarters the gap
    prev = diff;
  }
}

TEST_CASE("ZOH is exact against a fine-step simulation of the continuous system", "[model][discretization][zoh]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd(2, 2);
  m.A << 0, 1, -9, -0.3;
  m.B = Eigen::MatrixXd(2, 1);
  m.B << 0, 2;
  m.c = Eigen::Vector2d(0, -1);
  const double dt = 0.05;
  const LinearModel d = discretize_zoh(m, dt);
  const Eigen::Vector2d x(0.4, -0.2);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.8);
  // RK4 with 1000 substeps as the second method.
  Eigen::VectorXd y = x;
  for (int i = 0; i < 1000; ++i) y = rk4_step(m, y, u, u, i * dt / 1000, dt / 1000, dt);
  const Eigen::VectorXd z = d.A * x + d.B * u + d.c;
  CHECK((z - y).norm() < 1e-12);
}

TEST_CASE("discretization rejects bad sizes and dt", "[model][discretization][zoh][bad-input]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd::Identity(2, 2);
  m.B = Eigen::MatrixXd::Zero(3, 1);
  CHECK_THROWS_WITH(discretize_zoh(m, 0.1), Catch::Contains("model.B") && Catch::Contains("expected 2 rows"));
  m.B = Eigen::MatrixXd::Zero(2, 1);
  CHECK_THROWS_AS(discretize_zoh(m, 0.0), InputError);
  CHECK_THROWS_AS(discretize_zoh(m, std::nan("")), InputError);
}

TEST_CASE("Euler follows its formulas and keeps the outputs", "[model][discretization][euler]") {
  const ContinuousModel m = three_state_model();
  const double dt = 0.02;
  const LinearModel d = discretize_euler(m, dt);
  CHECK(d.A == Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, 3) + m.A * dt));
  CHECK(d.B == Eigen::MatrixXd(m.B * dt));
  CHECK(d.c == Eigen::VectorXd(m.c * dt));
  CHECK(d.C == m.C);
  CHECK(d.D == m.D);
  CHECK(d.hold_offset.size() == 0);
  CHECK(d.output_names == std::vector<std::string>{"y0", "y1"});
  d.validate();
}

TEST_CASE("Tustin follows its formulas; a first-order lag in closed form", "[model][discretization][tustin]") {
  SECTION("three states: (I - A dt/2) Ad = I + A dt/2, (I - A dt/2) Bd = B dt, (I - A dt/2) cd = c dt") {
    const ContinuousModel m = three_state_model();
    const double dt = 0.05;
    const LinearModel d = discretize_tustin(m, dt);
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(3, 3), M = I - m.A * dt / 2;
    CHECK((M * d.A - (I + m.A * dt / 2)).norm() < 1e-14);
    CHECK((M * d.B - m.B * dt).norm() < 1e-14);
    CHECK((M * d.c - m.c * dt).norm() < 1e-14);
    CHECK(d.C == m.C);
    CHECK(d.D == m.D);
    CHECK(d.hold_offset.size() == 0);
    d.validate();
  }
  SECTION("x' = -a x + b u + c: Ad = (1 - a dt/2)/(1 + a dt/2), Bd = b dt/(1 + a dt/2), cd = c dt/(1 + a dt/2)") {
    const double a = 3, b = 0.5, c = -0.2, dt = 0.1;
    const LinearModel d = discretize_tustin(first_order_lag(a, b, c), dt);
    CHECK(d.A(0, 0) == Approx((1 - a * dt / 2) / (1 + a * dt / 2)).epsilon(1e-15));
    CHECK(d.B(0, 0) == Approx(b * dt / (1 + a * dt / 2)).epsilon(1e-15));
    CHECK(d.c(0) == Approx(c * dt / (1 + a * dt / 2)).epsilon(1e-15));
  }
}

TEST_CASE("Tustin's transfer function is the bilinear map's with the held input's factor 2/(z + 1)",
          "[model][discretization][tustin]") {
  // A SISO system with feedthrough: a lightly damped second-order system and a zero.
  ContinuousModel m;
  m.A = Eigen::MatrixXd(2, 2);
  m.A << 0, 1, -25, -1.5;
  m.B = Eigen::MatrixXd(2, 1);
  m.B << 0, 1;
  m.C = Eigen::MatrixXd(1, 2);
  m.C << 3, 0.5;
  m.D = Eigen::MatrixXd::Constant(1, 1, 0.2);
  const double dt = 0.04;
  const LinearModel d = discretize_tustin(m, dt);
  using Complex = std::complex<double>;
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(2, 2);
  const Eigen::MatrixXcd A = m.A.cast<Complex>(), B = m.B.cast<Complex>(), C = m.C.cast<Complex>();
  const Eigen::MatrixXcd Ad = d.A.cast<Complex>(), Bd = d.B.cast<Complex>();
  const Complex D = m.D(0, 0);
  // The output map of the exact bilinear form (MATLAB's, in our state coordinate).
  const Eigen::MatrixXd Minv = (Eigen::MatrixXd::Identity(2, 2) - m.A * dt / 2).inverse();
  const Eigen::MatrixXcd Cb = (m.C * Minv).cast<Complex>();
  const Complex Db = D + (m.C * Minv * m.B)(0, 0) * dt / 2;
  for (double theta : {0.05, 0.4, 1.0, 2.0, 3.0}) {
    INFO("z = exp(i " << theta << ")");
    const Complex z = std::polar(1.0, theta);
    const Complex s = 2 / dt * (z - 1.0) / (z + 1.0);
    const Eigen::MatrixXcd to_state_c = (s * I - A).partialPivLu().solve(B);    // (sI - A)^-1 B
    const Eigen::MatrixXcd to_state_d = (z * I - Ad).partialPivLu().solve(Bd);  // (zI - Ad)^-1 Bd
    // C = I: the state transfer matrices.
    CHECK((to_state_d - 2.0 / (z + 1.0) * to_state_c).norm() < 1e-12 * to_state_c.norm());
    // Through the model's C, D: Gd(z) = 2/(z + 1) (Gc(s) - D) + D.
    const Complex Gc = (C * to_state_c)(0, 0) + D;
    const Complex Gd = (C * to_state_d)(0, 0) + D;
    CHECK(std::abs(Gd - (2.0 / (z + 1.0) * (Gc - D) + D)) < 1e-12 * std::abs(Gc));
    // With the bilinear output map the same (Ad, Bd) give Gc(s) itself.
    const Complex Gb = (Cb * to_state_d)(0, 0) + Db;
    CHECK(std::abs(Gb - Gc) < 1e-12 * std::abs(Gc));
  }
}

TEST_CASE("Tustin refuses an eigenvalue at 2/dt", "[model][discretization][tustin][bad-input]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd(2, 2);
  m.A << 20, 1, 0, -1;  // eigenvalue 20 = 2/dt
  m.B = Eigen::MatrixXd::Ones(2, 1);
  std::string where;
  const std::string msg = error_of([&] { discretize_tustin(m, 0.1); }, &where);
  CHECK(where == "controller.dt");
  CHECK_THAT(msg, Catch::Contains("I - A dt/2 is singular") && Catch::Contains("eigenvalue 20") &&
                      Catch::Contains("2/dt = 20") && Catch::Contains("another dt"));
  CHECK_NOTHROW(discretize_tustin(m, 0.09));
  CHECK_NOTHROW(discretize_zoh(m, 0.1));
}

TEST_CASE("FOH of a first-order lag matches the closed form", "[model][discretization][foh]") {
  // x' = −a x + b u + c, y = C x + D u, h = dt, e = e^{−a h}:
  //   Φ = e,  Γ1 = (b/a)(1 − e),  Γ2 = ∫₀^h e^{−a(h−s)} b s/h ds = b (a h − 1 + e)/(a² h),
  //   Bd = Γ1 + (Φ − 1) Γ2,  cd = (c/a)(1 − e),  D' = D + C Γ2.
  const double a = 2.5, b = 0.7, c = 0.3, h = 0.1;
  ContinuousModel m = first_order_lag(a, b, c);
  m.C = Eigen::MatrixXd::Constant(1, 1, 2.0);
  m.D = Eigen::MatrixXd::Constant(1, 1, 0.5);
  const LinearModel d = discretize_foh(m, h);
  const double e = std::exp(-a * h);
  const double gamma1 = b / a * (1 - e), gamma2 = b * (a * h - 1 + e) / (a * a * h);
  CHECK(d.A(0, 0) == Approx(e).epsilon(1e-14));
  CHECK(d.hold_offset(0, 0) == Approx(gamma2).epsilon(1e-12));
  CHECK(d.B(0, 0) == Approx(gamma1 + (e - 1) * gamma2).epsilon(1e-13));
  CHECK(d.c(0) == Approx(c / a * (1 - e)).epsilon(1e-13));
  CHECK(d.C(0, 0) == 2.0);
  CHECK(d.D(0, 0) == Approx(0.5 + 2.0 * gamma2).epsilon(1e-14));
  d.validate();
  // For small h: Γ2 = (b h/2)(1 − a h/3) + O(h³) (the ramp's mean weight b h/2 at first order) and
  // Bd = Γ1 + (Φ − 1) Γ2 = b h (1 − a h/2) − a h · b h/2 + O(h³) = b h (1 − a h) + O(h³).
  const double fine_h = 1e-4;
  const LinearModel fine = discretize_foh(m, fine_h);
  CHECK(fine.hold_offset(0, 0) == Approx(b * fine_h / 2 * (1 - a * fine_h / 3)).epsilon(1e-7));
  CHECK(fine.B(0, 0) == Approx(b * fine_h * (1 - a * fine_h)).epsilon(1e-7));
}

TEST_CASE("FOH of a double integrator matches the closed form", "[model][discretization][foh]") {
  // e^{Aτ} B = [τ; 1]:  Φ = [[1, h], [0, 1]],  Γ1 = [h²/2; h],  Γ2 = ∫₀^h [h − s; 1] s/h ds = [h²/6; h/2],
  // Bd = Γ1 + (Φ − I) Γ2 = [h²/2 + h·h/2; h] = [h²; h].
  const double h = 0.37;
  ContinuousModel m = double_integrator();
  m.C = Eigen::MatrixXd(1, 2);
  m.C << 1, 0;  // position
  const LinearModel d = discretize_foh(m, h);
  const Eigen::Matrix2d Phi = (Eigen::Matrix2d() << 1, h, 0, 1).finished();
  const Eigen::Vector2d Gamma2(h * h / 6, h / 2), Bd(h * h, h);
  CHECK((d.A - Phi).norm() < 1e-14);
  CHECK((d.hold_offset - Gamma2).norm() < 1e-14);
  CHECK((d.B - Bd).norm() < 1e-14);
  CHECK(d.c.norm() == 0.0);
  REQUIRE(d.D.rows() == 1);
  CHECK(d.D(0, 0) == Approx(h * h / 6).epsilon(1e-13));  // D + C Γ2 with D = 0
}

TEST_CASE("FOH is exact for a ramped input against a fine-step simulation, in the state xi = x - G2 u",
          "[model][discretization][foh]") {
  const ContinuousModel m = three_state_model();
  const double dt = 0.08;
  const LinearModel d = discretize_foh(m, dt);
  const Eigen::MatrixXd& G2 = d.hold_offset;
  REQUIRE(G2.rows() == 3);
  REQUIRE(G2.cols() == 2);
  // Three periods with inputs u[0..3], each period's input ramping from u[k] to u[k+1].
  const std::vector<Eigen::VectorXd> u = {Eigen::Vector2d(0.8, -0.3), Eigen::Vector2d(-0.5, 0.4),
                                          Eigen::Vector2d(0.1, 1.2), Eigen::Vector2d(1.0, 0.0)};
  Eigen::VectorXd x = Eigen::Vector3d(0.4, -0.2, 0.1);
  Eigen::VectorXd xi = x - G2 * u[0];
  for (std::size_t k = 0; k + 1 < u.size(); ++k) {
    INFO("period " << k);
    // Outputs: C x + D u = C ξ + (D + C Γ2) u.
    CHECK((m.C * x + m.D * u[k] - (d.C * xi + d.D * u[k])).norm() < 1e-14);
    const int substeps = 1000;
    for (int i = 0; i < substeps; ++i) x = rk4_step(m, x, u[k], u[k + 1], i * dt / substeps, dt / substeps, dt);
    xi = d.A * xi + d.B * u[k] + d.c;
    CHECK((xi + G2 * u[k + 1] - x).norm() < 1e-12);
  }
  // The same x[k+1] from the physical-state form Φ x + (Γ1 − Γ2) u[k] + Γ2 u[k+1] + cd, with
  // Γ1 − Γ2 = Bd − Φ Γ2.
  const Eigen::VectorXd x0 = Eigen::Vector3d(0.4, -0.2, 0.1);
  const Eigen::VectorXd x1 = d.A * x0 + (d.B - d.A * G2) * u[0] + G2 * u[1] + d.c;
  Eigen::VectorXd y = x0;
  for (int i = 0; i < 1000; ++i) y = rk4_step(m, y, u[0], u[1], i * dt / 1000, dt / 1000, dt);
  CHECK((x1 - y).norm() < 1e-12);
}

TEST_CASE("discretization names round trip; discretize dispatches", "[model][discretization]") {
  const ContinuousModel m = three_state_model();
  for (Discretization method :
       {Discretization::zoh, Discretization::euler, Discretization::tustin, Discretization::foh}) {
    const std::string name = discretization_name(method);
    INFO(name);
    CHECK(parse_discretization(name, "model.discretization") == method);
    const LinearModel d = discretize(m, 0.05, method);
    d.validate();
    const LinearModel direct = method == Discretization::zoh      ? discretize_zoh(m, 0.05)
                               : method == Discretization::euler  ? discretize_euler(m, 0.05)
                               : method == Discretization::tustin ? discretize_tustin(m, 0.05)
                                                                  : discretize_foh(m, 0.05);
    CHECK(d.A == direct.A);
    CHECK(d.B == direct.B);
    CHECK(d.D == direct.D);
  }
  CHECK(std::string(discretization_name(Discretization::tustin)) == "tustin");
  std::string where;
  const std::string msg = error_of([&] { parse_discretization("bilinear", "model.discretization"); }, &where);
  CHECK(where == "model.discretization");
  CHECK_THAT(msg, Catch::Contains("expected one of zoh, euler, tustin, foh, got 'bilinear'"));
  CHECK_THROWS_AS(parse_discretization("ZOH", "x"), InputError);
}

TEST_CASE("FOH and Tustin agree with Octave's control package", "[model][discretization][foh][tustin]") {
  // Octave 7.3 with control 3.4 (its own FOH via an augmented exponential, its Tustin via SLICOT
  // AB04MD), for the three-state model:
  //   f = c2d(ss(A, B, C, D), 0.08, 'foh');  f.a, f.b, f.d, f.userdata (Γ2)
  //   t = c2d(ss(A, B, C, D), 0.05, 'tustin');  t.a (its B, C, D are in a scaled coordinate)
  const ContinuousModel m = three_state_model();
  Eigen::MatrixXd A(3, 3), B(3, 2), D(2, 2), G2(3, 2), At(3, 3);
  A << 0.9874123463614628, 0.078087291880948914, 0.0030683348993621514, -0.31173550054392329, 0.94836870042098831,
      0.075018956981586782, 0.015310624886253565, 0.00061366697987242996, 0.92313256152764356;
  B << 0.006354853358512479, 0.078549179138938663, 0.078690536141853229, -0.030728224970994603, 0.037001847708866317,
      -0.072676181944864304;
  D << 0.0010651449049494392, 0.039894672179398481, 0.25047117874732744, 0.036121168006148521;
  G2 << 0.0010651449049494392, 0.039894672179398481, 0.039905077892135307, -0.0052487222504946432, 0.019481360198740236,
      -0.038745529131395846;
  At << 0.99507988429618033, 0.049261231711016797, 0.001201493456366263, -0.19680462815279393, 0.97044926844067159,
      0.048059738254650521, 0.0097320969965667345, 0.00024029869127325265, 0.95122537313881139;
  const LinearModel f = discretize_foh(m, 0.08);
  CHECK((f.A - A).norm() < 1e-14);
  CHECK((f.B - B).norm() < 1e-14);
  CHECK((f.D - D).norm() < 1e-14);
  CHECK((f.hold_offset - G2).norm() < 1e-14);
  CHECK(f.C == m.C);
  CHECK((discretize_tustin(m, 0.05).A - At).norm() < 1e-14);
}
