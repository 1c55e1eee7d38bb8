// The session's estimator built for a scenario (make_loop_estimator): every kind builds for the
// Tumbller and the differential drive, the KF tracks a noisy simulated linear trajectory, the
// linear MHE agrees with the KF while it is full-information, and bad fields are named.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/control/controller.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/sim/loop_estimator.hpp"
#include "session_fixtures.hpp"

namespace {

using mpc::Session;

Session diffdrive_session() {
  Session s;
  s.name = "diffdrive goal";
  s.model = "diffdrive";
  s.controller.dt = 0.1;
  s.controller.horizon = 10;
  s.controller.Q = Eigen::Vector3d(10, 10, 0.1).asDiagonal();
  s.controller.QN = 10 * s.controller.Q;
  s.controller.R = Eigen::Vector2d(1, 1).asDiagonal();
  s.controller.input_min = {0.0, -1.0};
  s.controller.input_max = {0.5, 1.0};
  s.reference.kind = "constant";
  s.reference.base = {1.5, 1.5, 0.0};
  s.simulation.duration = 5;
  s.simulation.initial_state = {0.1, 0.1, 0.0};
  return s;
}

/// where() of the InputError make_loop_estimator throws ("" if none).
std::string error_field(const Session& s) {
  const mpc::Scenario sc = mpc::build_scenario(s);
  try {
    (void)mpc::make_loop_estimator(sc);
  } catch (const mpc::InputError& e) {
    return e.where();
  }
  return "";
}

/// A noisy linear run of the scenario's discrete model: x_{k+1} = A x_k + B u_k + c + w_k,
/// y_k = x_k[measured] + v_k, u_k = −K x_k + a sine (so the filter's input matters).
struct LinearRun {
  Eigen::MatrixXd x, y, u;  // nx x T, ny x T, nu x T
};
LinearRun simulate_linear(const mpc::Scenario& sc, const mpc::LoopEstimator& le, const Eigen::VectorXd& q_std,
                          int steps, unsigned seed) {
  const auto& m = sc.problem.model;
  const int nx = m.nx(), nu = m.nu();
  // The LQR gain stabilises the open-loop-unstable Tumbller so a long linear run stays bounded.
  const Eigen::MatrixXd K =
      mpc::lqr_gain(m.A, m.B, Eigen::MatrixXd::Identity(nx, nx), Eigen::MatrixXd::Identity(nu, nu));
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  LinearRun r;
  r.x.resize(nx, steps);
  r.y.resize(le.ny(), steps);
  r.u.resize(nu, steps);
  Eigen::VectorXd x = sc.x0;
  for (int k = 0; k < steps; ++k) {
    r.x.col(k) = x;
    for (int i = 0; i < le.ny(); ++i) r.y(i, k) = x(le.measured[i]) + le.noise_std(i) * n01(rng);
    r.u.col(k) = -K * x + Eigen::VectorXd::Constant(nu, 0.3 * std::sin(0.05 * k));
    Eigen::VectorXd w(nx);
    for (int i = 0; i < nx; ++i) w(i) = q_std(i) * n01(rng);
    x = m.A * x + m.B * r.u.col(k) + m.c + w;
  }
  return r;
}

/// x̂ after each sample: sample 0 update only, then predict(u_{k−1}), update(y_k).
Eigen::MatrixXd run_filter(mpc::Estimator& est, const mpc::LoopEstimator& le, const LinearRun& r) {
  est.reset(le.x0, le.P0);
  Eigen::MatrixXd xh(est.nx(), r.x.cols());
  for (int k = 0; k < r.x.cols(); ++k) {
    if (k > 0) est.predict(r.u.col(k - 1));
    est.update(r.y.col(k));
    xh.col(k) = est.estimate();
  }
  return xh;
}

double rms(const Eigen::VectorXd& e) { return std::sqrt(e.squaredNorm() / static_cast<double>(e.size())); }

Session tumbller_kf_session() {
  Session s = mpc::test::tumbller_sine_session();
  s.estimator.kind = "kf";
  s.estimator.measured = {"x", "theta"};
  s.estimator.measurement_noise = {0.01, 0.02};
  s.estimator.process_noise = {1e-4, 2e-3, 1e-4, 2e-3};
  s.estimator.initial_std = {0.05, 0.5, 0.05, 0.5};
  s.estimator.initial_error = {0.0, 0.3, 0.0, -0.4};
  return s;
}

}  // namespace

TEST_CASE("every estimator kind builds for the Tumbller and the differential drive", "[loop-estimator]") {
  REQUIRE(mpc::estimator_kinds() == std::vector<std::string>{"none", "kf", "ekf", "mhe"});
  for (const Session& base : {mpc::test::tumbller_sine_session(), diffdrive_session()}) {
    for (const std::string& kind : mpc::estimator_kinds()) {
      INFO(base.model << " " << kind);
      Session s = base;
      s.estimator.kind = kind;
      s.estimator.measured = {"x", base.model == "tumbller" ? "theta" : "y"};
      s.estimator.horizon = 5;
      const mpc::Scenario sc = mpc::build_scenario(s);
      const mpc::LoopEstimator le = mpc::make_loop_estimator(sc);
      const int nx = sc.problem.nx();
      REQUIRE(le.ny() == 2);
      REQUIRE(le.noise_std.size() == 2);
      CHECK(le.noise_std.isApproxToConstant(mpc::kDefaultMeasurementNoise));
      REQUIRE(le.x0.isApprox(sc.x0));
      REQUIRE(le.P0.isApprox(Eigen::MatrixXd::Identity(nx, nx) * 1e-4));
      REQUIRE(le.H.rows() == 2);
      REQUIRE(le.H.cols() == nx);
      REQUIRE(le.H(0, le.measured[0]) == 1.0);
      if (kind == "none") {
        CHECK(le.estimator == nullptr);
        continue;
      }
      REQUIRE(le.estimator != nullptr);
      mpc::Estimator& est = *le.estimator;
      REQUIRE(est.nx() == nx);
      REQUIRE(est.ny() == 2);
      // A few samples of the true state at rest/operating point: the estimate stays there.
      est.reset(le.x0, le.P0);
      const Eigen::VectorXd u = sc.plant->operating_input();
      Eigen::VectorXd x = sc.x0;
      for (int k = 0; k < 8; ++k) {
        if (k > 0) {
          est.predict(u);
          x = sc.problem.model.A * x + sc.problem.model.B * u + sc.problem.model.c;
        }
        REQUIRE(est.update(le.H * x));
      }
      REQUIRE(est.estimate().allFinite());
      // The EKF's model is the nonlinear plant, which the moving diff drive's linear model (the
      // "truth" here) departs from; at the Tumbller's rest point both agree.
      if (!(kind == "ekf" && base.model == "diffdrive")) CHECK((est.estimate() - x).norm() < 1e-3);
    }
  }
}

TEST_CASE("KF on a noisy linear Tumbller run: measured RMSE below the noise, unmeasured states converge",
          "[loop-estimator]") {
  const Session s = tumbller_kf_session();
  const mpc::Scenario sc = mpc::build_scenario(s);
  const mpc::LoopEstimator le = mpc::make_loop_estimator(sc);
  REQUIRE(dynamic_cast<mpc::KalmanFilter*>(le.estimator.get()) != nullptr);
  const Eigen::VectorXd q_std = Eigen::Map<const Eigen::VectorXd>(s.estimator.process_noise.data(), 4);
  const int T = 2000;
  const LinearRun r = simulate_linear(sc, le, q_std, T, 7);
  const Eigen::MatrixXd xh = run_filter(*le.estimator, le, r);
  const Eigen::MatrixXd err = xh - r.x;
  // Measured states (x, theta): after the first second, better than the raw sensor.
  for (int i = 0; i < le.ny(); ++i) {
    const int si = le.measured[i];
    const double e = rms(err.row(si).tail(T - 100).transpose());
    const double raw = rms((r.y.row(i) - r.x.row(si)).tail(T - 100).transpose());
    INFO("state " << si << " rmse " << e << " raw " << raw);
    CHECK(e < le.noise_std(i));
    CHECK(e < 0.8 * raw);
  }
  // Unmeasured velocities start 0.3 and 0.4 off and converge: the late error is well below the
  // initial one and consistent with the filter's own steady-state standard deviation.
  const Eigen::MatrixXd& P = *le.estimator->covariance();
  for (int si : {1, 3}) {
    const double e0 = std::abs(err(si, 0));
    const double e_late = rms(err.row(si).tail(T / 2).transpose());
    const double sd = std::sqrt(P(si, si));
    INFO("state " << si << " initial " << e0 << " late rmse " << e_late << " filter std " << sd);
    CHECK(e0 > 0.29);
    CHECK(e_late < 0.5 * e0);
    CHECK(e_late < 1.3 * sd);
    CHECK(e_late > 0.7 * sd);
  }
  // Normalised innovations are consistent with the model: mean NIS ≈ ny.
  auto* kf = dynamic_cast<mpc::KalmanFilter*>(le.estimator.get());
  kf->reset(le.x0, le.P0);
  double nis = 0.0;
  int count = 0;
  for (int k = 0; k < T; ++k) {
    if (k > 0) kf->predict(r.u.col(k - 1));
    kf->update(r.y.col(k));
    if (k >= 100) {
      nis += kf->nis();
      ++count;
    }
  }
  nis /= count;
  CHECK(nis == Approx(2.0).margin(0.3));
}

TEST_CASE("linear MHE agrees with the KF while full-information and stays close to it after", "[loop-estimator]") {
  Session s = tumbller_kf_session();
  s.controller.solver.name = "ipm";
  s.estimator.kind = "mhe";
  s.estimator.horizon = 15;
  const mpc::Scenario sc = mpc::build_scenario(s);
  const mpc::LoopEstimator mhe = mpc::make_loop_estimator(sc);
  s.estimator.kind = "kf";
  const mpc::LoopEstimator kf = mpc::make_loop_estimator(mpc::build_scenario(s));
  const Eigen::VectorXd q_std = Eigen::Map<const Eigen::VectorXd>(s.estimator.process_noise.data(), 4);
  const int T = 400;
  const LinearRun r = simulate_linear(sc, kf, q_std, T, 11);
  const Eigen::MatrixXd xk = run_filter(*kf.estimator, kf, r);
  const Eigen::MatrixXd xm = run_filter(*mhe.estimator, mhe, r);
  // Window not yet full (reset + 15 samples): the MHE is the full-information estimate = KF.
  for (int k = 0; k <= 15; ++k) {
    INFO("sample " << k);
    CHECK((xm.col(k) - xk.col(k)).lpNorm<Eigen::Infinity>() < 1e-4);
  }
  for (int si = 0; si < 4; ++si) {
    const double ek = rms((xk - r.x).row(si).tail(T - 50).transpose());
    const double em = rms((xm - r.x).row(si).tail(T - 50).transpose());
    INFO("state " << si << " kf " << ek << " mhe " << em);
    CHECK(em < 1.5 * ek);
  }
}

TEST_CASE("the mhe takes the session's solver unless it needs the MPC structure", "[loop-estimator]") {
  mpc::SolverConfig c;
  c.name = "admm";
  c.admm.eps_abs = 1e-7;
  CHECK(mpc::mhe_solver(c).name == "admm");
  CHECK(mpc::mhe_solver(c).admm.eps_abs == 1e-7);
  c.name = "riccati";
  CHECK(mpc::mhe_solver(c).name == "ipm");
  c.name = "active-set";
  CHECK(mpc::mhe_solver(c).name == "ipm");
}

TEST_CASE("bad estimator fields give errors naming the field", "[loop-estimator][bad-input]") {
  const Session good = tumbller_kf_session();
  REQUIRE(error_field(good).empty());
  auto with = [&](auto edit) {
    Session s = good;
    edit(s);
    return error_field(s);
  };
  CHECK(with([](Session& s) { s.estimator.kind = "ukf"; }) == "estimator.kind");
  CHECK(with([](Session& s) { s.estimator.measured = {"x", "z"}; }) == "estimator.measured[1]");
  CHECK(with([](Session& s) { s.estimator.measured = {"x", "x"}; }) == "estimator.measured[1]");
  CHECK(with([](Session& s) { s.estimator.measurement_noise = {0.1, 0.1, 0.1}; }) == "estimator.measurement_noise");
  CHECK(with([](Session& s) { s.estimator.measurement_noise = {0.1, 0.0}; }) == "estimator.measurement_noise[1]");
  CHECK(with([](Session& s) { s.estimator.process_noise = {1, 1}; }) == "estimator.process_noise");
  CHECK(with([](Session& s) { s.estimator.process_noise = {1, -1, 1, 1}; }) == "estimator.process_noise[1]");
  CHECK(with([](Session& s) { s.estimator.initial_std = {1, 1, 1, std::nan("")}; }) == "estimator.initial_std[3]");
  CHECK(with([](Session& s) { s.estimator.initial_error = {1}; }) == "estimator.initial_error");
  CHECK(with([](Session& s) { s.estimator.gate_probability = 1.0; }) == "estimator.gate_probability");
  CHECK(with([](Session& s) {
          s.estimator.kind = "mhe";
          s.estimator.gate_probability = 0.99;
        }) == "estimator.gate_probability");
  CHECK(with([](Session& s) {
          s.estimator.kind = "mhe";
          s.estimator.horizon = 0;
        }) == "estimator.horizon");
  CHECK(with([](Session& s) {
          s.estimator.kind = "mhe";
          s.estimator.process_noise = {1e-3, 0, 1e-3, 1e-3};
        }) == "estimator.process_noise[1]");
  CHECK(with([](Session& s) { s.estimator.log.measurement = {"enc"}; }) == "estimator.log.measurement");
  CHECK(with([](Session& s) { s.estimator.log.input = {"u", "v"}; }) == "estimator.log.input");
  // The message lists what is expected.
  Session s = good;
  s.estimator.measured = {"z"};
  try {
    (void)mpc::make_loop_estimator(mpc::build_scenario(s));
    FAIL("no error");
  } catch (const mpc::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("unknown state 'z'") && Catch::Contains("x, x_dot, theta, theta_dot"));
  }
}
