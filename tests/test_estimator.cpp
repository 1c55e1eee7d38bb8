// Kalman filters, gating and the differential-drive model: statistical consistency (NIS, NEES,
// error covariance vs P), Joseph-form SPD over long runs, steady-state gain = limit of the
// time-varying gain, KKF, tilt KF vs complementary filter, gating of corrupt IMU samples, EKF.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "mpc/bench/estimation_bench.hpp"
#include "mpc/common/error.hpp"
#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/ekf.hpp"
#include "mpc/estimation/estimator.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/estimation/tilt.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"

using namespace mpc;

namespace {

/// Constant-velocity target, position measured: A = [1 dt; 0 1], H = [1 0].
KalmanModel cv_model(double dt, double q, double r) {
  KalmanModel m;
  m.A = Eigen::Matrix2d{{1.0, dt}, {0.0, 1.0}};
  m.B = Eigen::Vector2d(0.5 * dt * dt, dt);
  m.H = Eigen::RowVector2d(1.0, 0.0);
  m.Q = q * Eigen::Matrix2d{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
  m.R = Eigen::MatrixXd::Constant(1, 1, r);
  return m;
}

/// Samples w ~ N(0, Σ) with the Cholesky factor L of Σ.
Eigen::VectorXd draw(GaussianRng& rng, const Eigen::MatrixXd& L) {
  Eigen::VectorXd z(L.rows());
  for (int i = 0; i < z.size(); ++i) z(i) = rng.normal();
  return L * z;
}

double min_eig(const Eigen::MatrixXd& P) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff();
}

}  // namespace

TEST_CASE("chi-square quantiles match the table", "[estimator][gating]") {
  CHECK(chi2_quantile(1, 0.999) == Approx(10.828).epsilon(1e-4));
  CHECK(chi2_quantile(2, 0.999) == Approx(13.816).epsilon(1e-4));
  CHECK(chi2_quantile(4, 0.999) == Approx(18.467).epsilon(1e-4));
  CHECK(chi2_quantile(10, 0.95) == Approx(18.307).epsilon(1e-4));
  CHECK(chi2_quantile(3, 0.5) == Approx(2.366).epsilon(1e-3));
  CHECK(chi2_quantile(2, 0.9) == Approx(-2.0 * std::log(0.1)).epsilon(1e-10));  // closed form for 2 dof
  CHECK_THROWS_AS(chi2_quantile(0, 0.9), InputError);
  CHECK_THROWS_AS(chi2_quantile(2, 1.0), InputError);
}

TEST_CASE("KF on a linear system is statistically consistent", "[estimator][kalman]") {
  const double dt = 0.1, q = 0.5, r = 0.04;
  const KalmanModel m = cv_model(dt, q, r);
  KalmanFilter kf(m);
  GaussianRng rng(42);
  const Eigen::MatrixXd Lq = m.Q.llt().matrixL(), Lr = m.R.llt().matrixL();
  const Eigen::Matrix2d P0 = Eigen::Vector2d(1.0, 1.0).asDiagonal();
  Eigen::VectorXd x = draw(rng, P0.llt().matrixL());
  kf.reset(Eigen::Vector2d::Zero(), P0);
  Eigen::VectorXd u(1);
  const int K = 20000, burn = 100;
  double nis = 0.0, nees = 0.0;
  Eigen::Matrix2d err_cov = Eigen::Matrix2d::Zero();
  int n = 0;
  for (int k = 0; k < K; ++k) {
    if (k > 0) {
      u(0) = std::sin(0.01 * k);
      x = m.A * x + m.B * u + draw(rng, Lq);
      kf.predict(u);
    }
    const Eigen::VectorXd y = m.H * x + draw(rng, Lr);
    REQUIRE(kf.update(y));
    if (k >= burn) {
      const Eigen::Vector2d e = x - kf.estimate();
      nis += kf.nis();
      nees += e.dot(kf.covariance()->ldlt().solve(e));
      err_cov += e * e.transpose();
      ++n;
    }
  }
  nis /= n;
  nees /= n;
  err_cov /= n;
  // E[NIS] = ny = 1, E[NEES] = nx = 2; the mean of n chi-square samples has std sqrt(2 dof / n)
  // (less for correlated samples would not hold; these are nearly white): a 5-sigma band.
  CHECK(nis == Approx(1.0).margin(5.0 * std::sqrt(2.0 / n)));
  CHECK(nees == Approx(2.0).margin(5.0 * std::sqrt(4.0 / n) * 3.0));
  const Eigen::MatrixXd& P = *kf.covariance();  // steady state by now
  CHECK(err_cov(0, 0) == Approx(P(0, 0)).epsilon(0.1));
  CHECK(err_cov(1, 1) == Approx(P(1, 1)).epsilon(0.1));
  CHECK(err_cov(0, 1) == Approx(P(0, 1)).epsilon(0.15));
}

TEST_CASE("Joseph form keeps P symmetric positive definite with ill-conditioned R", "[estimator][kalman]") {
  // Two positions, one measured almost exactly (R = 1e-10), one barely (R = 1e6), with a
  // slowly coupled dynamics; 10⁴ steps.
  KalmanModel m;
  m.A = Eigen::Matrix3d{{1.0, 0.1, 0.0}, {0.0, 1.0, 0.0}, {0.001, 0.0, 0.999}};
  m.B = Eigen::MatrixXd::Zero(3, 0);
  m.H = Eigen::Matrix<double, 2, 3>{{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}};
  m.Q = Eigen::Vector3d(1e-9, 1e-6, 1e-8).asDiagonal();
  m.R = Eigen::Vector2d(1e-10, 1e6).asDiagonal();
  KalmanFilter kf(m);
  kf.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d(1e4, 1e4, 1e4).asDiagonal());
  GaussianRng rng(3);
  double worst = 1.0, asym = 0.0;
  const Eigen::VectorXd u(0);
  for (int k = 0; k < 10000; ++k) {
    kf.predict(u);
    kf.update(Eigen::Vector2d(1e-5 * rng.normal(), 1e3 * rng.normal()));
    const Eigen::MatrixXd& P = *kf.covariance();
    worst = std::min(worst, min_eig(P) / P.cwiseAbs().maxCoeff());
    asym = std::max(asym, (P - P.transpose()).cwiseAbs().maxCoeff());
  }
  CHECK(worst > 0.0);
  CHECK(asym == 0.0);  // re-symmetrized exactly
  CHECK(kf.covariance()->allFinite());
}

TEST_CASE("steady-state gain is the limit of the time-varying gain", "[estimator][kalman]") {
  const KalmanModel m = cv_model(0.05, 2.0, 0.01);
  SteadyStateKalmanFilter ss(m);
  CHECK(ss.dare().converged);
  CHECK(ss.dare().iterations < 40);  // doubling converges quadratically
  // The DARE residual vanishes.
  const Eigen::MatrixXd& P = ss.dare().P_prior;
  const Eigen::MatrixXd S = m.H * P * m.H.transpose() + m.R;
  const Eigen::MatrixXd res =
      m.A * P * m.A.transpose() - m.A * P * m.H.transpose() * S.inverse() * m.H * P * m.A.transpose() + m.Q - P;
  CHECK(res.cwiseAbs().maxCoeff() < 1e-10 * (1.0 + P.cwiseAbs().maxCoeff()));
  KalmanFilter kf(m);
  kf.reset(Eigen::Vector2d::Zero(), 100.0 * Eigen::Matrix2d::Identity());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1), y(1);
  for (int k = 0; k < 3000; ++k) {
    kf.predict(u);
    y(0) = std::sin(0.01 * k);
    kf.update(y);
  }
  CHECK((kf.gain() - ss.gain()).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((*kf.covariance() - *ss.covariance()).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("kinematic KF recovers position from noisy position and acceleration", "[estimator][kalman][kkf]") {
  const double dt = 0.02, sp = 0.05, sa = 0.2;
  KalmanFilter kkf = make_kinematic_kf(dt, 2, 1.0, sp, sa);
  REQUIRE(kkf.nx() == 6);
  REQUIRE(kkf.ny() == 4);
  // Eq. 28–29 structure.
  CHECK(kkf.model().A(0, 2) == Approx(dt));
  CHECK(kkf.model().A(0, 4) == Approx(0.5 * dt * dt));
  CHECK(kkf.model().H(2, 4) == 1.0);
  CHECK(kkf.model().H(3, 5) == 1.0);
  GaussianRng rng(11);
  const double w = 0.8, rad = 1.0;  // circle: p = r [cos wt, sin wt]
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0 << rad, 0, 0, rad * w, -rad * w * w, 0;
  kkf.reset(x0, 0.01 * Eigen::MatrixXd::Identity(6, 6));
  double se = 0.0, se_raw = 0.0;
  int n = 0;
  const Eigen::VectorXd u(0);
  for (int k = 0; k < 3000; ++k) {
    const double t = k * dt;
    const Eigen::Vector2d p(rad * std::cos(w * t), rad * std::sin(w * t));
    const Eigen::Vector2d a = -w * w * p;
    if (k > 0) kkf.predict(u);
    Eigen::Vector4d y;
    y << p(0) + sp * rng.normal(), p(1) + sp * rng.normal(), a(0) + sa * rng.normal(), a(1) + sa * rng.normal();
    kkf.update(y);
    if (k > 200) {
      se += (kkf.estimate().head(2) - p).squaredNorm();
      se_raw += (y.head(2) - p).squaredNorm();
      ++n;
    }
  }
  const double rmse = std::sqrt(se / n), rmse_raw = std::sqrt(se_raw / n);
  CHECK(rmse < 0.5 * rmse_raw);  // fusing beats the raw position by a wide margin
  CHECK(rmse < 0.03);
}

TEST_CASE("tilt KF beats the complementary filter at every noise level", "[estimator][tilt]") {
  const auto rows = run_tilt_bench();
  REQUIRE(rows.size() >= 3);
  for (const auto& r : rows) {
    INFO("angle noise " << r.angle_noise << ": KF " << r.kf_rmse << ", CF " << r.cf_rmse);
    CHECK(r.kf_rmse < r.cf_rmse);
  }
  // Bit-reproducible: the same seed gives the same numbers.
  const auto again = run_tilt_bench();
  CHECK(again[0].kf_rmse == rows[0].kf_rmse);
  CHECK(again[2].cf_rmse == rows[2].cf_rmse);
}

TEST_CASE("gating drops corrupt accel-z samples and counts them", "[estimator][gating]") {
  // Raw IMU counts: upright a_z is 17000–18000 (paper sec. VIII-A); I²C corruption drops it to
  // 0 and below. Range gate on a_z, rate gate on both channels.
  const double dt = 0.01, g_counts = 17500.0;
  GateSettings gs;
  gs.y_min = Eigen::Vector2d(-12000.0, 12000.0);
  gs.y_max = Eigen::Vector2d(12000.0, 22000.0);
  gs.max_rate = Eigen::Vector2d(4e5, 4e5);  // counts/s: far above what a rocking robot produces
  gs.dt = dt;
  auto run = [&](bool corrupt, bool gated, int& dropped, double& max_err) {
    TiltKalmanFilter kf(dt, {0.01, 1e-3, 0.02}, gated ? gs : GateSettings{});
    kf.reset(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity() * 0.01);
    GaussianRng rng(5);
    max_err = 0.0;
    Eigen::VectorXd u(1), y(2);
    for (int k = 0; k < 2000; ++k) {
      const double t = k * dt, th = 0.2 * std::sin(2.0 * t);
      if (k > 0) {
        u(0) = 0.4 * std::cos(2.0 * (t - 0.5 * dt)) + 0.01 * rng.normal();
        kf.predict(u);
      }
      y(0) = g_counts * std::sin(th) + 100.0 * rng.normal();
      y(1) = g_counts * std::cos(th) + 100.0 * rng.normal();
      if (corrupt && k % 97 == 50) y(1) = (k % 2 ? 0.0 : -300.0);  // the spikes of Figure 17
      kf.update(y);
      if (k > 100) max_err = std::max(max_err, std::abs(kf.estimate()(0) - th));
    }
    dropped = kf.dropped();
  };
  int expected = 0;
  for (int k = 0; k < 2000; ++k) expected += (k % 97 == 50);
  int d_clean = -1, d_corrupt = -1, d_ungated = -1;
  double e_clean = 0, e_corrupt = 0, e_ungated = 0;
  run(false, true, d_clean, e_clean);
  run(true, true, d_corrupt, e_corrupt);
  run(true, false, d_ungated, e_ungated);
  CHECK(d_clean == 0);
  CHECK(d_corrupt == expected);
  CHECK(d_ungated == 0);
  CHECK(e_corrupt < 0.05);
  CHECK(e_corrupt == Approx(e_clean).margin(0.01));
  CHECK(e_ungated > 5.0 * e_corrupt);  // the spikes reach the estimate without the gate
}

TEST_CASE("gate verdicts: range, rate since the last accepted sample, NaN, Mahalanobis", "[estimator][gating]") {
  GateSettings gs;
  gs.y_min = Eigen::VectorXd::Constant(1, 0.0);
  gs.y_max = Eigen::VectorXd::Constant(1, 10.0);
  gs.max_rate = Eigen::VectorXd::Constant(1, 10.0);
  gs.dt = 0.1;  // at most 1 per sample
  MeasurementGate g(gs, 1);
  auto feed = [&](double v) {
    const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, v);
    const GateVerdict verdict = g.screen(y);
    g.record(verdict, y);
    return verdict;
  };
  CHECK(feed(5.0) == GateVerdict::accepted);
  CHECK(feed(5.5) == GateVerdict::accepted);
  CHECK(feed(8.0) == GateVerdict::too_fast);  // 2.5 in one sample
  CHECK(feed(7.4) == GateVerdict::accepted);  // 1.9 over two samples since 5.5
  CHECK(feed(11.0) == GateVerdict::out_of_range);
  CHECK(feed(std::nan("")) == GateVerdict::non_finite);
  CHECK(g.counts().too_fast == 1);
  CHECK(g.counts().out_of_range == 1);
  CHECK(g.counts().non_finite == 1);
  CHECK(g.dropped() == 3);
  // Bad settings name the field.
  GateSettings bad;
  bad.max_rate = Eigen::VectorXd::Constant(2, 1.0);
  CHECK_THROWS_WITH(MeasurementGate(bad, 2), Catch::Contains("gate.dt"));
  bad.dt = 0.1;
  bad.y_min = Eigen::VectorXd::Zero(3);
  bad.y_max = Eigen::VectorXd::Zero(3);
  CHECK_THROWS_WITH(MeasurementGate(bad, 2), Catch::Contains("gate.y_min"));

  // Chi-square gate on a KF: a 20-sigma outlier is dropped, ordinary samples pass.
  GateSettings chi;
  chi.chi2_probability = 0.999;
  KalmanFilter kf(cv_model(0.1, 0.1, 0.01), chi);
  kf.reset(Eigen::Vector2d::Zero(), 0.01 * Eigen::Matrix2d::Identity());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1), y = Eigen::VectorXd::Zero(1);
  for (int k = 0; k < 50; ++k) {
    kf.predict(u);
    CHECK(kf.update(y));
  }
  const double sigma = std::sqrt(kf.innovation_covariance()(0, 0));
  kf.predict(u);
  y(0) = 20.0 * sigma;
  CHECK_FALSE(kf.update(y));
  CHECK(kf.gate().counts().innovation == 1);
  CHECK(kf.nis() > chi2_quantile(1, 0.999));
  CHECK(kf.estimate().norm() < 1e-12);  // the outlier left the estimate alone
}

TEST_CASE("differential drive model: registry, controllable linearization, EKF", "[estimator][models][diffdrive]") {
  const RobotModel& model = builtin_models().get("diffdrive");
  CHECK(model.default_session == "diffdrive_goal.yaml");
  CHECK(model.nx() == 3);
  CHECK(model.nu() == 2);
  std::shared_ptr<const Plant> plant = model.make_plant(model.default_parameters());
  const ContinuousModel lin = plant->linearize();
  Eigen::MatrixXd ctrb(3, 6);
  ctrb << lin.B, lin.A * lin.B, lin.A * lin.A * lin.B;
  CHECK(Eigen::FullPivLU<Eigen::MatrixXd>(ctrb).rank() == 3);
  // Affine term: f(x_op, u_op) = A x_op + B u_op + c.
  Eigen::VectorXd f(3);
  plant->dynamics(0.0, plant->operating_state(), plant->operating_input(), f);
  CHECK((lin.A * plant->operating_state() + lin.B * plant->operating_input() + lin.c - f).norm() < 1e-12);
  auto P = model.default_parameters();
  P.set("v0", 0.0);
  CHECK_THROWS_WITH(model.make_plant(P), Catch::Contains("model.parameters.v0"));

  // EKF on the plant discretized by RK4 (Jacobians by finite differences of the step), positions
  // measured: the unmeasured heading is recovered while the robot drives a curve.
  const double dt = 0.05;
  auto f_d = std::make_shared<PlantDiscretization>(plant, dt, PlantDiscretization::Method::rk4, 2);
  auto h = std::make_shared<LinearMeasurement>(Eigen::Matrix<double, 2, 3>{{1, 0, 0}, {0, 1, 0}});
  ExtendedKalmanFilter ekf(f_d, h, Eigen::Vector3d(1e-6, 1e-6, 1e-4).asDiagonal(), 1e-4 * Eigen::Matrix2d::Identity());
  Eigen::Vector3d x(0.0, 0.0, 0.6);
  ekf.reset(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1e-2, 1e-2, 1.0).asDiagonal());
  GaussianRng rng(9);
  Eigen::VectorXd xn(3);
  const Eigen::Vector2d u(0.3, 0.4);
  for (int k = 0; k < 200; ++k) {
    if (k > 0) {
      f_d->step(x, u, xn);
      x = xn;
      ekf.predict(u);
    }
    ekf.update(Eigen::Vector2d(x(0) + 0.01 * rng.normal(), x(1) + 0.01 * rng.normal()));
  }
  CHECK(std::abs(ekf.estimate()(2) - x(2)) < 0.05);
  CHECK((ekf.estimate().head(2) - x.head(2)).norm() < 0.02);
  CHECK(min_eig(*ekf.covariance()) > 0.0);
}

TEST_CASE("estimators reject bad models and sizes with named fields", "[estimator][bad-input]") {
  KalmanModel m = cv_model(0.1, 1.0, 1.0);
  m.R = -m.R;
  CHECK_THROWS_WITH(KalmanFilter(m), Catch::Contains("estimator.R"));
  m = cv_model(0.1, 1.0, 1.0);
  m.H = Eigen::MatrixXd::Ones(1, 3);
  CHECK_THROWS_WITH(KalmanFilter(m), Catch::Contains("estimator.H"));
  KalmanFilter kf(cv_model(0.1, 1.0, 1.0));
  CHECK_THROWS_WITH(kf.reset(Eigen::Vector3d::Zero(), Eigen::Matrix2d::Identity()), Catch::Contains("estimator.x0"));
  CHECK_THROWS_WITH(make_kinematic_kf(0.0), Catch::Contains("estimator.dt"));
  CHECK_THROWS_WITH(ComplementaryFilter(0.01, 1.5), Catch::Contains("estimator.alpha"));
}
