// Table III (MHE vs KKF on the differential drive) and Figure 3 (tilt KF vs complementary
// filter) of the paper's sec. VI.
#include "mpc/bench/estimation_bench.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "mpc/common/error.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/estimation/tilt.hpp"
#include "mpc/models/diffdrive.hpp"
#include "mpc/solvers/admm.hpp"

namespace mpc {

// [SECTION] Differential drive, eq. 39

namespace {

class DiffDriveDiscrete final : public DiscreteModel {
 public:
  explicit DiffDriveDiscrete(double dt) : dt_(dt) {}
  int nx() const override { return 3; }
  int nu() const override { return 2; }
  /// Forward Euler of the kinematics: x⁺ = x + dt f(x, u), Fx = I + dt ∂f/∂x, Fu = dt ∂f/∂u.
  void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> x_next) override {
    Eigen::Vector3d f;
    diffdrive_kinematics(x, u, f);
    x_next = x + dt_ * f;
  }
  void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) override {
    Eigen::Matrix3d fx;
    Eigen::Matrix<double, 3, 2> fu;
    diffdrive_jacobians(x, u, fx, fu);
    Fx = Eigen::Matrix3d::Identity() + dt_ * fx;
    Fu = dt_ * fu;
  }

 private:
  double dt_;
};

}  // namespace

std::shared_ptr<DiscreteModel> make_diffdrive_discrete(double dt) {
  if (!(dt > 0.0)) throw InputError("estimator.dt", "must be > 0, got " + std::to_string(dt));
  return std::make_shared<DiffDriveDiscrete>(dt);
}

MheMeasurement diffdrive_position_accel_measurement(double dt) {
  const double w = 1.0 / (dt * dt);
  MheMeasurement m;
  m.C.assign(3, Eigen::MatrixXd::Zero(4, 3));
  for (int i = 0; i < 2; ++i) {
    m.C[0](i, i) = 1.0;
    m.C[0](2 + i, i) = w;
    m.C[1](2 + i, i) = -2.0 * w;
    m.C[2](2 + i, i) = w;
  }
  return m;
}

SolverConfig Table3Settings::default_mhe_solver() {
  SolverConfig c;
  c.name = "admm";
  c.admm.eps_abs = 1e-6;
  c.admm.eps_rel = 1e-6;
  c.admm.max_iter = 20000;
  return c;
}

// [SECTION] LTV MPC for the goal-reaching loop

namespace {

/// Goal-reaching MPC on eq. 39 re-linearized each step about the previous plan (shifted):
///   min Σ_{k=1}^{N−1} ‖q_k − g‖²_Q + ‖q_N − g‖²_QN + Σ ‖u_k‖²_R
///   s.t. q_0 = x, q_{k+1} = A_k q_k + B_k u_k + c_k, u_min ≤ u_k ≤ u_max.
/// The linearization speed is kept at least 0.05 m/s so the lateral direction stays
/// controllable while the robot stands. P is fixed; A changes values (same pattern) per step.
class DiffDriveLtvMpc {
 public:
  DiffDriveLtvMpc(double dt, int N, const Eigen::Vector3d& goal) : N_(N), goal_(goal), model_(dt) {
    const int nx = 3, nu = 2;
    n_ = (N + 1) * nx + N * nu;
    m_ = (N + 1) * nx + N * nu;
    const Eigen::Vector3d Q(4.0, 4.0, 0.02), QN(40.0, 40.0, 0.2);
    const Eigen::Vector2d R(1.0, 0.2);
    std::vector<Eigen::Triplet<double>> tp;
    for (int k = 0; k <= N; ++k)
      for (int i = 0; i < nx; ++i) tp.emplace_back(k * nx + i, k * nx + i, k == 0 ? 0.0 : (k == N ? QN(i) : Q(i)));
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) tp.emplace_back(ui(k) + i, ui(k) + i, R(i));
    qp_.P.resize(n_, n_);
    qp_.P.setFromTriplets(tp.begin(), tp.end());
    qp_.P.makeCompressed();
    std::vector<Eigen::Triplet<double>> ta;
    for (int i = 0; i < nx; ++i) ta.emplace_back(i, i, 1.0);
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nx; ++i) {
        const int row = (k + 1) * nx + i;
        ta.emplace_back(row, (k + 1) * nx + i, 1.0);
        for (int j = 0; j < nx; ++j) ta.emplace_back(row, k * nx + j, 0.0);
        for (int j = 0; j < nu; ++j) ta.emplace_back(row, ui(k) + j, 0.0);
      }
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) ta.emplace_back((N + 1) * nx + k * nu + i, ui(k) + i, 1.0);
    qp_.A.resize(m_, n_);
    qp_.A.setFromTriplets(ta.begin(), ta.end());
    qp_.A.makeCompressed();
    qp_.q = Eigen::VectorXd::Zero(n_);
    for (int k = 1; k <= N; ++k) qp_.q.segment(k * nx, nx) = -(k == N ? QN : Q).cwiseProduct(goal_);
    qp_.l = Eigen::VectorXd::Zero(m_);
    qp_.u = Eigen::VectorXd::Zero(m_);
    for (int k = 0; k < N; ++k) {
      qp_.l.segment((N + 1) * nx + k * nu, nu) = Eigen::Vector2d(-0.4, -1.5);
      qp_.u.segment((N + 1) * nx + k * nu, nu) = Eigen::Vector2d(0.4, 1.5);
    }
    Xb_ = Eigen::MatrixXd::Zero(nx, N + 1);
    Ub_ = Eigen::MatrixXd::Zero(nu, N);
    AdmmSettings s;
    s.eps_abs = 1e-5;
    s.eps_rel = 1e-5;
    solver_ = make_admm_solver(s);
    fill(Eigen::Vector3d::Zero());
    solver_->setup(qp_);
  }

  void reset(const Eigen::Vector3d& x) {
    Ub_.setZero();
    Ub_.row(0).setConstant(0.2);
    Xb_.col(0) = x;
    for (int k = 0; k < N_; ++k) model_.step(Xb_.col(k), Ub_.col(k), Xb_.col(k + 1));
    have_plan_ = false;
  }

  /// One step from the true state x; returns u0.
  Eigen::Vector2d step(const Eigen::Vector3d& x) {
    // Linearization trajectory: previous plan shifted by one, re-rolled from x.
    if (have_plan_) {
      for (int k = 0; k + 1 < N_; ++k) Ub_.col(k) = Ub_.col(k + 1);
    }
    Xb_.col(0) = x;
    for (int k = 0; k < N_; ++k) model_.step(Xb_.col(k), Ub_.col(k), Xb_.col(k + 1));
    fill(x);
    solver_->update_matrices(qp_.P, qp_.A);
    solver_->update_bounds(qp_.l, qp_.u);
    const QpResult& r = solver_->solve();
    if (is_success(r.status) || r.status == SolveStatus::max_iterations) {
      for (int k = 0; k < N_; ++k) Ub_.col(k) = r.x.segment(ui(k), 2);
      have_plan_ = true;
    }
    return Ub_.col(0).cwiseMax(Eigen::Vector2d(-0.4, -1.5)).cwiseMin(Eigen::Vector2d(0.4, 1.5));
  }

 private:
  int ui(int k) const { return (N_ + 1) * 3 + k * 2; }

  void fill(const Eigen::Vector3d& x) {
    double* val = qp_.A.valuePtr();
    qp_.l.head(3) = x;
    qp_.u.head(3) = x;
    Eigen::Matrix3d Fx;
    Eigen::Matrix<double, 3, 2> Fu;
    Eigen::Vector3d fx;
    Eigen::Vector2d ub;
    for (int k = 0; k < N_; ++k) {
      ub = Ub_.col(k);
      if (std::abs(ub(0)) < 0.05) ub(0) = 0.05;
      model_.jacobians(Xb_.col(k), ub, Fx, Fu);
      model_.step(Xb_.col(k), ub, fx);
      const Eigen::Vector3d c = fx - Fx * Xb_.col(k) - Fu * ub;
      for (int i = 0; i < 3; ++i) {
        const int row = (k + 1) * 3 + i;
        qp_.l(row) = c(i);
        qp_.u(row) = c(i);
      }
      // Column-major values: column k*3+j holds rows; find by scanning (small).
      for (int j = 0; j < 3; ++j) set(val, (k + 1) * 3, k * 3 + j, -Fx.col(j));
      for (int j = 0; j < 2; ++j) set(val, (k + 1) * 3, ui(k) + j, -Fu.col(j));
    }
  }

  void set(double* val, int row0, int col, const Eigen::Vector3d& v) {
    for (int p = qp_.A.outerIndexPtr()[col]; p < qp_.A.outerIndexPtr()[col + 1]; ++p) {
      const int r = qp_.A.innerIndexPtr()[p] - row0;
      if (r >= 0 && r < 3) val[p] = v(r);
    }
  }

  int N_, n_ = 0, m_ = 0;
  Eigen::Vector3d goal_;
  DiffDriveDiscrete model_;
  Qp qp_;
  std::unique_ptr<QpSolver> solver_;
  Eigen::MatrixXd Xb_, Ub_;
  bool have_plan_ = false;
};

struct RunData {
  Eigen::MatrixXd x;  // 3 x K, true states at the samples
  Eigen::MatrixXd u;  // 2 x K, commanded inputs (u_k applied after sample k)
  Eigen::MatrixXd y;  // 4 x K, [p_x, p_y, a_x, a_y] measurements
};

RunData simulate_run(const Table3Settings& s, std::uint64_t seed) {
  const int K = static_cast<int>(std::lround(s.duration / s.dt)) + 1;
  GaussianRng rng(seed);
  DiffDriveDiscrete plant(s.dt);
  DiffDriveLtvMpc mpc(s.dt, 20, Eigen::Vector3d(1.5, 1.5, 0.0));
  RunData d;
  d.x = Eigen::MatrixXd::Zero(3, K);
  d.u = Eigen::MatrixXd::Zero(2, K);
  d.y = Eigen::MatrixXd::Zero(4, K);
  Eigen::Vector3d x(0.1, 0.1, 0.0);
  mpc.reset(x);
  Eigen::Vector3d xn;
  for (int k = 0; k < K; ++k) {
    d.x.col(k) = x;
    // Acceleration as the backward second difference of the true positions (at rest before t = 0).
    const Eigen::Vector2d p0 = x.head(2);
    const Eigen::Vector2d p1 = k >= 1 ? Eigen::Vector2d(d.x.col(k - 1).head(2)) : p0;
    const Eigen::Vector2d p2 = k >= 2 ? Eigen::Vector2d(d.x.col(k - 2).head(2)) : p1;
    const Eigen::Vector2d a = (p0 - 2.0 * p1 + p2) / (s.dt * s.dt);
    d.y(0, k) = p0(0) + s.sigma_pos * rng.normal();
    d.y(1, k) = p0(1) + s.sigma_pos * rng.normal();
    d.y(2, k) = a(0) + s.sigma_acc * rng.normal();
    d.y(3, k) = a(1) + s.sigma_acc * rng.normal();
    const Eigen::Vector2d u = mpc.step(x);
    d.u.col(k) = u;
    const Eigen::Vector2d u_true(u(0) + s.sigma_v * rng.normal(), u(1) + s.sigma_omega * rng.normal());
    plant.step(x, u_true, xn);
    x = xn;
  }
  return d;
}

using Clock = std::chrono::steady_clock;

struct EstimatorScore {
  double ex = 0.0, ey = 0.0, pos = 0.0, time_us = 0.0;
  int iters = 0;
};

/// Replays one run through an estimator; nu = 2 feeds the commanded inputs, 0 none (KKF).
EstimatorScore score(Estimator& est, const RunData& d, int nu, const MovingHorizonEstimator* mhe) {
  const int K = static_cast<int>(d.x.cols());
  EstimatorScore sc;
  double t_total = 0.0;
  long iters = 0;
  for (int k = 0; k < K; ++k) {
    const auto t0 = Clock::now();
    if (k > 0) est.predict(d.u.col(k - 1).head(nu));
    est.update(d.y.col(k));
    t_total += std::chrono::duration<double>(Clock::now() - t0).count();
    if (mhe) iters += mhe->last_iterations();
    const double ex = std::abs(est.estimate()(0) - d.x(0, k));
    const double ey = std::abs(est.estimate()(1) - d.x(1, k));
    sc.ex += ex;
    sc.ey += ey;
    sc.pos += std::hypot(ex, ey);
  }
  sc.ex /= K;
  sc.ey /= K;
  sc.pos /= K;
  sc.time_us = 1e6 * t_total / K;
  sc.iters = static_cast<int>(iters / K);
  return sc;
}

}  // namespace

Table3 run_table3(const Table3Settings& s) {
  if (s.runs < 1) throw InputError("bench.runs", "must be >= 1");
  Table3 out;
  out.settings = s;
  const int nh = static_cast<int>(s.horizons.size());
  out.rows.resize(nh + 1);
  for (int h = 0; h < nh; ++h) {
    out.rows[h].estimator = "MHE";
    out.rows[h].horizon = s.horizons[h];
  }
  out.rows[nh].estimator = "KKF";
  out.rows[nh].variables = 6;
  const double sp2 = s.sigma_pos * s.sigma_pos;
  for (int run = 0; run < s.runs; ++run) {
    const RunData d = simulate_run(s, s.seed + static_cast<std::uint64_t>(run));
    out.steps = static_cast<int>(d.x.cols());
    out.final_distance += (d.x.col(d.x.cols() - 1).head(2) - Eigen::Vector2d(1.5, 1.5)).norm() / s.runs;
    const Eigen::Vector3d x0(0.1, 0.1, 0.0);
    for (int h = 0; h < nh; ++h) {
      MheSettings ms;
      ms.horizon = s.horizons[h];
      ms.noise = MheNoise::input;
      ms.Q = Eigen::Vector2d(s.sigma_v * s.sigma_v, s.sigma_omega * s.sigma_omega).asDiagonal();
      ms.R = Eigen::Vector4d(sp2, sp2, s.sigma_acc * s.sigma_acc, s.sigma_acc * s.sigma_acc).asDiagonal();
      ms.arrival_covariance = Eigen::Vector3d(0.03 * 0.03, 0.03 * 0.03, 0.05 * 0.05).asDiagonal();
      ms.gauss_newton_iterations = s.gauss_newton_iterations;
      ms.solver = s.mhe_solver;
      MovingHorizonEstimator mhe(make_diffdrive_discrete(s.dt), diffdrive_position_accel_measurement(s.dt), ms);
      mhe.reset(x0, Eigen::Vector3d(1e-4, 1e-4, 1e-4).asDiagonal());
      const EstimatorScore sc = score(mhe, d, 2, &mhe);
      Table3Row& row = out.rows[h];
      row.variables = mhe.num_variables();
      row.error_x += sc.ex / s.runs;
      row.error_y += sc.ey / s.runs;
      row.position_error_sum += sc.pos;
      row.solve_time_us += sc.time_us / s.runs;
      row.qp_iterations += sc.iters;
      row.failed_solves += mhe.failed_solves();
    }
    KalmanFilter kkf = make_kinematic_kf(s.dt, 2, s.kkf_q, s.sigma_pos, s.sigma_acc);
    Eigen::VectorXd kx0 = Eigen::VectorXd::Zero(6);
    kx0.head(2) = x0.head(2);
    Eigen::VectorXd p0(6);
    p0 << 1e-4, 1e-4, 1e-4, 1e-4, 1e-2, 1e-2;
    kkf.reset(kx0, p0.asDiagonal());
    const EstimatorScore sc = score(kkf, d, 0, nullptr);
    Table3Row& row = out.rows[nh];
    row.error_x += sc.ex / s.runs;
    row.error_y += sc.ey / s.runs;
    row.position_error_sum += sc.pos;
    row.solve_time_us += sc.time_us / s.runs;
  }
  for (int h = 0; h < nh; ++h) out.rows[h].qp_iterations /= s.runs;
  return out;
}

std::string format_table3(const Table3& t) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "Table III: differential drive, %d runs x %d samples (dt %.3g s), noise pos %.3g m, acc %.3g m/s^2, "
                "v %.3g m/s, omega %.3g rad/s; final distance to goal %.3f m\n",
                t.settings.runs, t.steps, t.settings.dt, t.settings.sigma_pos, t.settings.sigma_acc, t.settings.sigma_v,
                t.settings.sigma_omega, t.final_distance);
  s += buf;
  s += "estimator  horizon  #var  error x [m]  error y [m]  sum pos err [m]  time/step [us]  QP iter  failed\n";
  for (const auto& r : t.rows) {
    std::snprintf(buf, sizeof buf, "%-9s  %7d  %4d  %11.4f  %11.4f  %15.4f  %14.1f  %7d  %6d\n", r.estimator.c_str(),
                  r.horizon, r.variables, r.error_x, r.error_y, r.position_error_sum, r.solve_time_us, r.qp_iterations,
                  r.failed_solves);
    s += buf;
  }
  return s;
}

// [SECTION] Figure 3: tilt

std::vector<TiltRow> run_tilt_bench(const TiltBenchSettings& s) {
  constexpr double g = 9.81;
  const double pi = std::numbers::pi;
  const int K = static_cast<int>(std::lround(s.duration / s.dt));
  std::vector<TiltRow> rows;
  for (std::size_t level = 0; level < s.angle_noise.size(); ++level) {
    const double sa = s.angle_noise[level];
    GaussianRng rng(s.seed + level);
    TiltNoise tn;
    tn.gyro_std = s.gyro_std;
    tn.bias_walk_std = 1e-3;
    tn.angle_std = sa;
    TiltKalmanFilter kf(s.dt, tn);
    ComplementaryFilter cf(s.dt, s.alpha);
    kf.reset(Eigen::Vector2d::Zero(), Eigen::Vector2d(0.01, 0.01).asDiagonal());
    cf.reset(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
    Eigen::VectorXd u(1), y(2);
    double se_kf = 0.0, se_cf = 0.0;
    int counted = 0;
    for (int k = 0; k <= K; ++k) {
      const double t = k * s.dt;
      const double th = 0.3 * std::sin(pi * t) + 0.1 * std::sin(2.6 * pi * t);
      if (k > 0) {
        // Gyro: mean rate over the last period (exact increment) + bias + noise.
        const double tp = t - s.dt;
        const double thp = 0.3 * std::sin(pi * tp) + 0.1 * std::sin(2.6 * pi * tp);
        u(0) = (th - thp) / s.dt + s.gyro_bias + s.gyro_std * rng.normal();
        kf.predict(u);
        cf.predict(u);
      }
      y(0) = g * std::sin(th) + g * sa * rng.normal();
      y(1) = g * std::cos(th) + g * sa * rng.normal();
      kf.update(y);
      cf.update(y);
      if (t >= 1.0) {
        se_kf += std::pow(kf.estimate()(0) - th, 2);
        se_cf += std::pow(cf.estimate()(0) - th, 2);
        ++counted;
      }
    }
    rows.push_back({sa, std::sqrt(se_kf / counted), std::sqrt(se_cf / counted)});
  }
  return rows;
}

std::string format_tilt_bench(const std::vector<TiltRow>& rows) {
  std::string s = "Figure 3: tilt estimation RMSE [rad]\naccel angle noise [rad]  KF RMSE    CF RMSE    KF/CF\n";
  char buf[128];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "%23.3f  %9.5f  %9.5f  %5.2f\n", r.angle_noise, r.kf_rmse, r.cf_rmse,
                  r.kf_rmse / r.cf_rmse);
    s += buf;
  }
  return s;
}

}  // namespace mpc
