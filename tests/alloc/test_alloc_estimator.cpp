// Estimator predict/update allocate nothing after setup: KF, steady-state KF, tilt KF,
// complementary filter, EKF, linear MHE (window filling and sliding) and the nonlinear
// Gauss–Newton MHE on the differential drive (matrix updates every step).
#include <catch2/catch.hpp>
#include <cmath>

#include "alloc_counter.hpp"
#include "mpc/bench/estimation_bench.hpp"
#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/ekf.hpp"
#include "mpc/estimation/estimator.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/estimation/mhe.hpp"
#include "mpc/estimation/tilt.hpp"

using namespace mpc;

namespace {

/// Runs `steps` predict/update pairs with inputs u(k) and measurements y(k).
template <class U, class Y>
void drive(Estimator& est, int k0, int steps, U&& u, Y&& y) {
  for (int k = k0; k < k0 + steps; ++k) {
    est.predict(u(k));
    est.update(y(k));
  }
}

}  // namespace

TEST_CASE("Kalman filters allocate nothing per step", "[alloc][estimator]") {
  KalmanFilter kkf = make_kinematic_kf(0.01, 2, 1.0, 0.05, 0.5);
  GateSettings chi;
  chi.chi2_probability = 0.999;
  KalmanFilter gated = make_kinematic_kf(0.01, 2, 1.0, 0.05, 0.5, chi);
  KalmanModel m = kkf.model();
  SteadyStateKalmanFilter ss(m);
  GateSettings raw;
  raw.y_min = Eigen::Vector2d(-2e4, 1e4);
  raw.y_max = Eigen::Vector2d(2e4, 2.2e4);
  raw.max_rate = Eigen::Vector2d(1e6, 1e6);
  raw.dt = 0.01;
  TiltKalmanFilter tilt(0.01, {}, raw);
  ComplementaryFilter cf(0.01, 0.98, raw);
  kkf.reset(Eigen::VectorXd::Zero(6), Eigen::MatrixXd::Identity(6, 6));
  gated.reset(Eigen::VectorXd::Zero(6), Eigen::MatrixXd::Identity(6, 6));
  ss.reset(Eigen::VectorXd::Zero(6), Eigen::MatrixXd::Identity(6, 6));
  tilt.reset(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity());
  cf.reset(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  const Eigen::VectorXd none(0);
  Eigen::Vector4d y4;
  Eigen::VectorXd w(1);
  Eigen::Vector2d a;
  auto y_kin = [&](int k) -> const Eigen::Vector4d& {
    y4 << std::sin(0.01 * k), std::cos(0.01 * k), 0.1, (k % 50 == 0) ? 1e3 : -0.1;  // some gated out
    return y4;
  };
  auto u_none = [&](int) -> const Eigen::VectorXd& { return none; };
  auto u_gyro = [&](int k) -> const Eigen::VectorXd& {
    w(0) = 0.2 * std::cos(0.01 * k);
    return w;
  };
  auto y_acc = [&](int k) -> const Eigen::Vector2d& {
    a << 17500 * std::sin(0.2 * std::sin(0.01 * k)), (k % 37 == 0) ? 0.0 : 17500 * std::cos(0.2 * std::sin(0.01 * k));
    return a;
  };
  test::AllocationCounter c;
  drive(kkf, 0, 500, u_none, y_kin);
  drive(gated, 0, 500, u_none, y_kin);
  drive(ss, 0, 500, u_none, y_kin);
  drive(tilt, 0, 500, u_gyro, y_acc);
  drive(cf, 0, 500, u_gyro, y_acc);
  CHECK(c.count() == 0);
  CHECK(gated.dropped() > 0);
  CHECK(tilt.dropped() > 0);
}

TEST_CASE("EKF allocates nothing per step", "[alloc][estimator]") {
  auto f = make_diffdrive_discrete(0.1);
  auto h = std::make_shared<LinearMeasurement>(Eigen::Matrix<double, 2, 3>{{1, 0, 0}, {0, 1, 0}});
  ExtendedKalmanFilter ekf(f, h, 1e-4 * Eigen::Matrix3d::Identity(), 1e-2 * Eigen::Matrix2d::Identity());
  ekf.reset(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());
  Eigen::Vector2d u(0.3, 0.1), y;
  test::AllocationCounter c;
  for (int k = 0; k < 200; ++k) {
    ekf.predict(u);
    y << 0.03 * k, 0.001 * k * k;
    ekf.update(y);
  }
  CHECK(c.count() == 0);
}

TEST_CASE("MHE predict/update allocate nothing after setup", "[alloc][mhe]") {
  SECTION("linear, window filling and sliding") {
    auto model =
        std::make_shared<LinearDiscreteModel>(Eigen::Matrix2d{{1.0, 0.1}, {0.0, 1.0}}, Eigen::Vector2d(0.005, 0.1));
    MheSettings s;
    s.horizon = 10;
    s.Q = 1e-3 * Eigen::Matrix2d::Identity();
    s.R = Eigen::MatrixXd::Constant(1, 1, 1e-2);
    s.x_min = Eigen::Vector2d(-10, -10);
    s.x_max = Eigen::Vector2d(10, 10);
    s.gate.y_min = Eigen::VectorXd::Constant(1, -5.0);
    s.gate.y_max = Eigen::VectorXd::Constant(1, 5.0);
    MovingHorizonEstimator mhe(model, MheMeasurement{{Eigen::RowVector2d(1.0, 0.0)}}, s);
    mhe.reset(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity());
    Eigen::VectorXd u(1), y(1);
    test::AllocationCounter c;
    for (int k = 0; k < 60; ++k) {
      if (k > 0) {
        u(0) = std::sin(0.1 * k);
        mhe.predict(u);
      }
      y(0) = (k % 13 == 5) ? 99.0 : 0.01 * k;  // some gated (P values change: update_matrices)
      mhe.update(y);
    }
    CHECK(c.count() == 0);
    CHECK(mhe.dropped() > 0);
    CHECK(mhe.failed_solves() == 0);
  }
  SECTION("nonlinear differential drive, Gauss-Newton") {
    MheSettings s;
    s.horizon = 10;
    s.noise = MheNoise::input;
    s.Q = Eigen::Vector2d(4e-4, 2.5e-3).asDiagonal();
    s.R = Eigen::Vector4d(0.01, 0.01, 0.04, 0.04).asDiagonal();
    s.gauss_newton_iterations = 2;
    MovingHorizonEstimator mhe(make_diffdrive_discrete(0.1), diffdrive_position_accel_measurement(0.1), s);
    mhe.reset(Eigen::Vector3d(0.1, 0.1, 0.0), 1e-4 * Eigen::Matrix3d::Identity());
    Eigen::Vector2d u(0.2, 0.1);
    Eigen::Vector4d y;
    test::AllocationCounter c;
    for (int k = 0; k < 40; ++k) {
      if (k > 0) mhe.predict(u);
      y << 0.1 + 0.02 * k, 0.1 + 0.001 * k * k, 0.0, 0.2;
      mhe.update(y);
    }
    CHECK(c.count() == 0);
  }
}
