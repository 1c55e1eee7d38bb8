// Moving horizon estimation: QP size (Table III counting), exactness on noise-free data,
// agreement with the KF while the window fills (full information = KF for linear-Gaussian
// problems), state bounds, only q/l/u changing for a linear model, Gauss–Newton on the
// differential drive, gating of missing samples, and the Table III comparison with the KKF.
#include <catch2/catch.hpp>
#include <cmath>

#include "mpc/bench/estimation_bench.hpp"
#include "mpc/common/error.hpp"
#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/estimation/mhe.hpp"

using namespace mpc;

namespace {

SolverConfig tight_admm() {
  SolverConfig c;
  c.name = "admm";
  c.admm.eps_abs = 1e-9;
  c.admm.eps_rel = 1e-9;
  c.admm.max_iter = 50000;
  return c;
}

/// Position/velocity with a force input, position measured.
struct LinearCase {
  double dt = 0.1;
  Eigen::Matrix2d A{{1.0, 0.1}, {0.0, 0.95}};
  Eigen::Vector2d B{0.005, 0.1};
  Eigen::RowVector2d C{1.0, 0.0};
  Eigen::Matrix2d Q = Eigen::Vector2d(1e-4, 1e-3).asDiagonal();
  double r = 1e-2;
};

MheSettings linear_settings(const LinearCase& c, int N) {
  MheSettings s;
  s.horizon = N;
  s.Q = c.Q;
  s.R = Eigen::MatrixXd::Constant(1, 1, c.r);
  s.solver = tight_admm();
  return s;
}

}  // namespace

TEST_CASE("MHE variable count reproduces Table III (5N + 3 on the 3-state drive)", "[mhe]") {
  for (int N : {6, 8, 10}) {
    MheSettings s;
    s.horizon = N;
    s.noise = MheNoise::input;  // w_k enters through the two inputs
    s.Q = Eigen::Vector2d(1e-4, 1e-3).asDiagonal();
    s.R = Eigen::Vector4d(1e-2, 1e-2, 1e-2, 1e-2).asDiagonal();
    MovingHorizonEstimator mhe(make_diffdrive_discrete(0.1), diffdrive_position_accel_measurement(0.1), s);
    // x_0..x_N (3 each) + w_0..w_{N-1} (2 each) = 3(N+1) + 2N.
    CHECK(mhe.num_variables() == 5 * N + 3);
    CHECK(mhe.num_constraints() == 3 * N + 3 * (N + 1));
  }
  MheSettings s;
  s.horizon = 6;
  s.noise = MheNoise::input;
  s.Q = Eigen::Vector2d(1e-4, 1e-3).asDiagonal();
  s.R = Eigen::Vector4d(1e-2, 1e-2, 1e-2, 1e-2).asDiagonal();
  CHECK(MovingHorizonEstimator(make_diffdrive_discrete(0.1), diffdrive_position_accel_measurement(0.1), s)
            .num_variables() == 33);
}

TEST_CASE("linear MHE on noise-free data reproduces the true trajectory", "[mhe]") {
  const LinearCase c;
  const int N = 8;
  auto model = std::make_shared<LinearDiscreteModel>(c.A, c.B);
  MovingHorizonEstimator mhe(model, MheMeasurement{{c.C}}, linear_settings(c, N));
  Eigen::Vector2d x(0.3, -0.2);
  mhe.reset(x, 1e-2 * Eigen::Matrix2d::Identity());
  Eigen::VectorXd u(1);
  int updates_after_fill = -1;
  double worst = 0.0;
  for (int k = 0; k < 60; ++k) {
    if (k > 0) {
      u(0) = std::sin(0.3 * (k - 1));
      x = c.A * x + c.B * u(0);
      mhe.predict(u);
    }
    REQUIRE(mhe.update(c.C * x));
    if (k > N + 1 && updates_after_fill < 0) updates_after_fill = mhe.matrix_updates();
    worst = std::max(worst, (mhe.estimate() - x).cwiseAbs().maxCoeff());
    CHECK(mhe.failed_solves() == 0);
  }
  CHECK(worst < 1e-5);
  CHECK(mhe.window_size() == N + 1);
  // Once the window has slid, P and A never change again: only q, l, u do.
  CHECK(mhe.matrix_updates() == updates_after_fill);
}

TEST_CASE("linear MHE equals the Kalman filter while the window fills", "[mhe][kalman]") {
  // Until the window is full the MHE is the full-information estimator with prior (x0, P0);
  // for a linear-Gaussian problem without active bounds its last state is the KF estimate.
  const LinearCase c;
  const int N = 12;
  auto model = std::make_shared<LinearDiscreteModel>(c.A, c.B);
  MovingHorizonEstimator mhe(model, MheMeasurement{{c.C}}, linear_settings(c, N));
  KalmanModel km;
  km.A = c.A;
  km.B = c.B;
  km.H = c.C;
  km.Q = c.Q;
  km.R = Eigen::MatrixXd::Constant(1, 1, c.r);
  KalmanFilter kf(km);
  const Eigen::Vector2d x0(0.1, 0.0);
  const Eigen::Matrix2d P0 = Eigen::Vector2d(0.04, 0.09).asDiagonal();
  mhe.reset(x0, P0);
  kf.reset(x0, P0);
  GaussianRng rng(4);
  Eigen::Vector2d x(0.25, 0.2);
  Eigen::VectorXd u(1), y(1);
  for (int k = 0; k <= N; ++k) {
    if (k > 0) {
      u(0) = 0.5;
      x = c.A * x + c.B * u(0) + Eigen::Vector2d(0.01 * rng.normal(), 0.03 * rng.normal());
      mhe.predict(u);
      kf.predict(u);
    }
    y(0) = x(0) + 0.1 * rng.normal();
    mhe.update(y);
    kf.update(y);
    INFO("sample " << k);
    CHECK((mhe.estimate() - kf.estimate()).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("MHE with state bounds keeps the estimate inside them", "[mhe]") {
  // A level near its upper limit 1.0, measured with large noise: unconstrained estimates
  // overshoot the limit, the bounded ones never do.
  auto model = std::make_shared<LinearDiscreteModel>(Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Zero(1, 1));
  MheSettings s;
  s.horizon = 5;
  s.Q = Eigen::MatrixXd::Constant(1, 1, 1e-3);
  s.R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  s.solver = tight_admm();
  MheSettings sb = s;
  sb.x_min = Eigen::VectorXd::Constant(1, 0.0);
  sb.x_max = Eigen::VectorXd::Constant(1, 1.0);
  MovingHorizonEstimator free(model, MheMeasurement{{Eigen::MatrixXd::Ones(1, 1)}}, s);
  MovingHorizonEstimator bounded(model, MheMeasurement{{Eigen::MatrixXd::Ones(1, 1)}}, sb);
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(1, 0.97);
  free.reset(x0, Eigen::MatrixXd::Constant(1, 1, 0.01));
  bounded.reset(x0, Eigen::MatrixXd::Constant(1, 1, 0.01));
  GaussianRng rng(8);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  double free_max = 0.0, bounded_max = 0.0, window_max = 0.0;
  for (int k = 0; k < 200; ++k) {
    if (k > 0) {
      free.predict(u);
      bounded.predict(u);
    }
    const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 0.97 + 0.1 * rng.normal());
    free.update(y);
    bounded.update(y);
    free_max = std::max(free_max, free.estimate()(0));
    bounded_max = std::max(bounded_max, bounded.estimate()(0));
    window_max = std::max(window_max, bounded.window_states().leftCols(bounded.window_size()).maxCoeff());
    CHECK(bounded.estimate()(0) >= -1e-6);
  }
  CHECK(free_max > 1.0);
  CHECK(bounded_max <= 1.0 + 1e-6);
  CHECK(window_max <= 1.0 + 1e-6);
}

TEST_CASE("nonlinear MHE on the differential drive: exact without noise, one Gauss-Newton step suffices",
          "[mhe][diffdrive]") {
  const double dt = 0.1;
  auto model = make_diffdrive_discrete(dt);
  auto make = [&](int gn) {
    MheSettings s;
    s.horizon = 8;
    s.noise = MheNoise::input;
    s.Q = Eigen::Vector2d(0.02 * 0.02, 0.05 * 0.05).asDiagonal();
    s.R = Eigen::Vector4d(0.01, 0.01, 0.04, 0.04).asDiagonal();
    s.arrival_covariance = Eigen::Vector3d(1e-3, 1e-3, 2.5e-3).asDiagonal();
    s.gauss_newton_iterations = gn;
    s.solver = tight_admm();
    return MovingHorizonEstimator(model, diffdrive_position_accel_measurement(dt), s);
  };
  // Noise-free run on a curve: a consistent model reproduces the truth.
  {
    MovingHorizonEstimator mhe = make(2);
    Eigen::VectorXd x(3), xn(3);
    x << 0.1, 0.1, 0.0;
    mhe.reset(x, 1e-4 * Eigen::Matrix3d::Identity());
    Eigen::MatrixXd hist(3, 80);
    double worst = 0.0;
    for (int k = 0; k < 80; ++k) {
      const Eigen::Vector2d u(0.3, 0.5 * std::sin(0.1 * k));
      hist.col(k) = x;
      const Eigen::Vector2d p1 = k >= 1 ? Eigen::Vector2d(hist.col(k - 1).head(2)) : Eigen::Vector2d(x.head(2));
      const Eigen::Vector2d p2 = k >= 2 ? Eigen::Vector2d(hist.col(k - 2).head(2)) : p1;
      Eigen::Vector4d y;
      y << x(0), x(1), (x.head(2) - 2.0 * p1 + p2) / (dt * dt);
      mhe.update(y);
      worst = std::max(worst, (mhe.estimate() - x).cwiseAbs().maxCoeff());
      model->step(x, u, xn);
      x = xn;
      mhe.predict(u);
    }
    CHECK(worst < 1e-4);
    CHECK(mhe.failed_solves() == 0);
  }
  // Noisy run: 1 GN iteration (warm-started from the shifted window) against 5 (converged).
  MovingHorizonEstimator gn1 = make(1), gn5 = make(5);
  Eigen::VectorXd x(3), xn(3);
  x << 0.1, 0.1, 0.0;
  gn1.reset(x, 1e-4 * Eigen::Matrix3d::Identity());
  gn5.reset(x, 1e-4 * Eigen::Matrix3d::Identity());
  GaussianRng rng(12);
  Eigen::MatrixXd hist(3, 120);
  double diff = 0.0, err = 0.0;
  double step_sum[3] = {0.0, 0.0, 0.0};
  for (int k = 0; k < 120; ++k) {
    hist.col(k) = x;
    const Eigen::Vector2d p1 = k >= 1 ? Eigen::Vector2d(hist.col(k - 1).head(2)) : Eigen::Vector2d(x.head(2));
    const Eigen::Vector2d p2 = k >= 2 ? Eigen::Vector2d(hist.col(k - 2).head(2)) : p1;
    Eigen::Vector4d y;
    y << x(0) + 0.1 * rng.normal(), x(1) + 0.1 * rng.normal(),
        (x.head(2) - 2.0 * p1 + p2) / (dt * dt) + Eigen::Vector2d(0.2 * rng.normal(), 0.2 * rng.normal());
    gn1.update(y);
    gn5.update(y);
    const auto& st = gn5.gauss_newton_steps();
    REQUIRE(st.size() == 5u);
    for (int i = 0; i < 3; ++i) step_sum[i] += st[i];
    diff += (gn1.estimate().head(2) - gn5.estimate().head(2)).norm();
    err += (gn5.estimate().head(2) - x.head(2)).norm();
    const Eigen::Vector2d u(0.3, 0.6 * std::sin(0.05 * k));
    const Eigen::Vector2d u_true(u(0) + 0.02 * rng.normal(), u(1) + 0.05 * rng.normal());
    model->step(x, u_true, xn);
    x = xn;
    gn1.predict(u);
    gn5.predict(u);
  }
  // The first step takes in the new sample; later ones only correct the linearization and
  // shrink fast (Gauss-Newton with a warm start from the shifted window).
  CHECK(step_sum[1] < 0.1 * step_sum[0]);
  CHECK(step_sum[2] < 0.3 * step_sum[1]);
  // One iteration per sample is as good as converged, relative to the estimation error.
  CHECK(diff < 0.1 * err);
  CHECK(gn1.failed_solves() == 0);
}

TEST_CASE("MHE drops gated samples and keeps going on the rest", "[mhe][gating]") {
  const LinearCase c;
  auto model = std::make_shared<LinearDiscreteModel>(c.A, c.B);
  MheSettings s = linear_settings(c, 6);
  s.gate.y_min = Eigen::VectorXd::Constant(1, -5.0);
  s.gate.y_max = Eigen::VectorXd::Constant(1, 5.0);
  MovingHorizonEstimator mhe(model, MheMeasurement{{c.C}}, s);
  Eigen::Vector2d x(0.0, 0.1);
  mhe.reset(x, 1e-2 * Eigen::Matrix2d::Identity());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1), y(1);
  int expected = 0;
  for (int k = 0; k < 40; ++k) {
    if (k > 0) {
      x = c.A * x;
      mhe.predict(u);
    }
    y(0) = x(0);
    if (k % 7 == 3) {
      y(0) = (k % 2) ? std::nan("") : 100.0;
      ++expected;
      CHECK_FALSE(mhe.update(y));
    } else {
      CHECK(mhe.update(y));
    }
    CHECK(mhe.estimate().allFinite());
  }
  CHECK(mhe.dropped() == expected);
  CHECK((mhe.estimate() - x).cwiseAbs().maxCoeff() < 1e-4);
  // The MHE has no innovation covariance: a chi-square gate is refused, naming the field.
  s.gate.chi2_probability = 0.99;
  CHECK_THROWS_WITH(MovingHorizonEstimator(model, MheMeasurement{{c.C}}, s), Catch::Contains("chi2_probability"));
}

TEST_CASE("Table III: MHE beats the kinematic KF summed over 10 seeds", "[mhe][table3]") {
  const Table3 t = run_table3();
  REQUIRE(t.rows.size() == 4u);
  const Table3Row& kkf = t.rows.back();
  REQUIRE(kkf.estimator == "KKF");
  const int vars[] = {33, 43, 53};
  for (int h = 0; h < 3; ++h) {
    const Table3Row& r = t.rows[h];
    INFO(format_table3(t));
    CHECK(r.variables == vars[h]);
    CHECK(r.position_error_sum < kkf.position_error_sum);
    CHECK(r.failed_solves == 0);
  }
  CHECK(t.final_distance < 0.1);  // the MPC brought the robot to the goal
  // Longer windows help (Table III's trend).
  CHECK(t.rows[2].position_error_sum < t.rows[0].position_error_sum);
}
