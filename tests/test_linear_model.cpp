// Discretization: zero-order hold against closed forms and against Euler for small dt.
#include <catch2/catch.hpp>
#include <cmath>

#include "mpc/common/error.hpp"
#include "mpc/model/linear_model.hpp"

using namespace mpc;

TEST_CASE("ZOH of a double integrator matches the closed form", "[model][zoh]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd::Zero(2, 2);
  m.A(0, 1) = 1;
  m.B = Eigen::MatrixXd::Zero(2, 1);
  m.B(1, 0) = 1;
  const double dt = 0.37;
  const LinearModel d = discretize_zoh(m, dt);
  Eigen::Matrix2d Ad;
  Ad << 1, dt, 0, 1;
  Eigen::Vector2d Bd(dt * dt / 2, dt);
  CHECK((d.A - Ad).norm() < 1e-13);
  CHECK((d.B - Bd).norm() < 1e-13);
  CHECK(d.c.norm() == 0.0);
  CHECK(d.dt == dt);
  CHECK(d.state_names.size() == 2);
}

TEST_CASE("ZOH of a scalar first-order system with an affine term", "[model][zoh]") {
  // x' = a x + b u + c  →  Ad = e^{a dt}, Bd = b (e^{a dt} − 1)/a, cd = c (e^{a dt} − 1)/a.
  const double a = -2.5, b = 0.7, c = 0.3, dt = 0.1;
  ContinuousModel m;
  m.A = Eigen::MatrixXd::Constant(1, 1, a);
  m.B = Eigen::MatrixXd::Constant(1, 1, b);
  m.c = Eigen::VectorXd::Constant(1, c);
  const LinearModel d = discretize_zoh(m, dt);
  const double e = std::exp(a * dt);
  CHECK(d.A(0, 0) == Approx(e).epsilon(1e-14));
  CHECK(d.B(0, 0) == Approx(b * (e - 1) / a).epsilon(1e-13));
  CHECK(d.c(0) == Approx(c * (e - 1) / a).epsilon(1e-13));
}

TEST_CASE("ZOH approaches Euler as dt shrinks, with O(dt^2) difference", "[model][zoh]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd(3, 3);
  m.A << 0, 1, 0, -4, -0.5, 1, 0.2, 0, -1;
  m.B = Eigen::MatrixXd(3, 2);
  m.B << 0, 1, 1, 0, 0.5, -1;
  m.c = Eigen::Vector3d(0.1, -0.2, 0.3);
  double prev = 0;
  for (double dt : {1e-2, 5e-3, 2.5e-3}) {
    const LinearModel z = discretize_zoh(m, dt), e = discretize_euler(m, dt);
    const double diff = (z.A - e.A).norm() + (z.B - e.B).norm() + (z.c - e.c).norm();
    CHECK(diff < 10 * dt * dt);
    if (prev > 0) CHECK(diff / prev == Approx(0.25).margin(0.03));  // halving dt quarters the gap
    prev = diff;
  }
}

TEST_CASE("ZOH is exact against a fine-step simulation of the continuous system", "[model][zoh]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd(2, 2);
  m.A << 0, 1, -9, -0.3;
  m.B = Eigen::MatrixXd(2, 1);
  m.B << 0, 2;
  m.c = Eigen::Vector2d(0, -1);
  const double dt = 0.05;
  const LinearModel d = discretize_zoh(m, dt);
  Eigen::Vector2d x(0.4, -0.2);
  const double u = 0.8;
  // RK4 with 1000 substeps as the second method.
  Eigen::Vector2d y = x;
  const double h = dt / 1000;
  auto f = [&](const Eigen::Vector2d& s) -> Eigen::Vector2d { return m.A * s + m.B * u + m.c; };
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d k1 = f(y), k2 = f(y + h / 2 * k1), k3 = f(y + h / 2 * k2), k4 = f(y + h * k3);
    y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const Eigen::Vector2d z = d.A * x + d.B * u + d.c;
  CHECK((z - y).norm() < 1e-12);
}

TEST_CASE("discretization rejects bad sizes and dt", "[model][zoh][bad-input]") {
  ContinuousModel m;
  m.A = Eigen::MatrixXd::Identity(2, 2);
  m.B = Eigen::MatrixXd::Zero(3, 1);
  CHECK_THROWS_WITH(discretize_zoh(m, 0.1), Catch::Contains("model.B") && Catch::Contains("expected 2 rows"));
  m.B = Eigen::MatrixXd::Zero(2, 1);
  CHECK_THROWS_AS(discretize_zoh(m, 0.0), InputError);
  CHECK_THROWS_AS(discretize_zoh(m, std::nan("")), InputError);
}
