// Moving horizon estimation as a QP (eq. 35–38), linear or Gauss–Newton for nonlinear dynamics.
#include "mpc/estimation/mhe.hpp"

#include <algorithm>
#include <cmath>

#include "mpc/common/error.hpp"

namespace mpc {

namespace {

constexpr double kOpen = 1e30;  // an infinite bound as the solvers read it (|v| ≥ kInfinity)

std::string dims(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + " x " + std::to_string(c); }

bool spd(const Eigen::MatrixXd& M) {
  if (!M.allFinite() || (M - M.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + M.cwiseAbs().maxCoeff()))
    return false;
  return Eigen::LLT<Eigen::MatrixXd>(M).info() == Eigen::Success;
}

void check_matrix(std::vector<std::string>& out, const Eigen::MatrixXd& M, Eigen::Index n, const char* field) {
  const std::string f = std::string("estimator.mhe.") + field;
  if (M.rows() != n || M.cols() != n)
    out.push_back(f + ": expected " + dims(n, n) + ", got " + dims(M.rows(), M.cols()));
  else if (!spd(M))
    out.push_back(f + ": must be symmetric positive definite");
}

/// Value index of entry (row, col) in a compressed column-major matrix (setup only).
int value_index(const SparseMatrix& M, int row, int col) {
  for (int p = M.outerIndexPtr()[col]; p < M.outerIndexPtr()[col + 1]; ++p)
    if (M.innerIndexPtr()[p] == row) return p;
  throw InputError("estimator.mhe", "internal: missing pattern entry");
}

}  // namespace

std::vector<std::string> MheSettings::validate(int nx, int nu, int ny) const {
  std::vector<std::string> out;
  if (horizon < 1) out.push_back("estimator.mhe.horizon: must be >= 1, got " + std::to_string(horizon));
  const int nw = noise == MheNoise::additive ? nx : nu;
  if (nw < 1) out.push_back("estimator.mhe.noise: input noise needs a model with inputs");
  check_matrix(out, Q, nw, "Q");
  check_matrix(out, R, ny, "R");
  if (arrival_covariance.size() != 0) check_matrix(out, arrival_covariance, nx, "arrival_covariance");
  if (x_min.size() != 0 && x_min.size() != nx)
    out.push_back("estimator.mhe.x_min: expected " + std::to_string(nx) + " entries, got " +
                  std::to_string(x_min.size()));
  if (x_max.size() != 0 && x_max.size() != nx)
    out.push_back("estimator.mhe.x_max: expected " + std::to_string(nx) + " entries, got " +
                  std::to_string(x_max.size()));
  if (x_min.size() == nx && x_max.size() == nx)
    for (int i = 0; i < nx; ++i)
      if (!(x_min(i) <= x_max(i)))
        out.push_back("estimator.mhe.x_min: entry " + std::to_string(i) + " must be <= x_max");
  if (gauss_newton_iterations < 1)
    out.push_back("estimator.mhe.gauss_newton_iterations: must be >= 1, got " +
                  std::to_string(gauss_newton_iterations));
  if (gate.chi2_probability != 0.0)
    out.push_back("estimator.mhe.gate.chi2_probability: MHE has no innovation covariance; must be 0");
  for (const auto& m : gate.validate(ny)) out.push_back("estimator.mhe." + m);
  for (const auto& m : solver.validate()) out.push_back(m);
  return out;
}

MovingHorizonEstimator::MovingHorizonEstimator(std::shared_ptr<DiscreteModel> model, MheMeasurement measurement,
                                               MheSettings settings)
    : model_(std::move(model)), meas_(std::move(measurement)), s_(std::move(settings)) {
  check_inputs();
  nw_ = s_.noise == MheNoise::additive ? nx_ : nu_;
  N_ = s_.horizon;
  S_ = static_cast<int>(meas_.C.size());
  n_ = (N_ + 1) * nx_ + N_ * nw_;
  m_ = N_ * nx_ + (N_ + 1) * nx_;
  if (model_->is_linear()) s_.gauss_newton_iterations = 1;
  gate_ = MeasurementGate(s_.gate, ny_);
  compute_weights();
  build_hessian_pattern();
  build_constraint_pattern();
  allocate_window();
  setup_solver();
  reset(Eigen::VectorXd::Zero(nx_), Eigen::MatrixXd::Identity(nx_, nx_));
}

void MovingHorizonEstimator::check_inputs() {
  if (!model_) throw InputError("estimator.mhe.model", "no model given");
  if (meas_.C.empty()) throw InputError("estimator.mhe.measurement", "needs at least one matrix C[0]");
  nx_ = model_->nx();
  nu_ = model_->nu();
  ny_ = static_cast<int>(meas_.C[0].rows());
  for (std::size_t j = 0; j < meas_.C.size(); ++j)
    if (meas_.C[j].rows() != ny_ || meas_.C[j].cols() != nx_)
      throw InputError("estimator.mhe.measurement.C[" + std::to_string(j) + "]",
                       "expected " + dims(ny_, nx_) + ", got " + dims(meas_.C[j].rows(), meas_.C[j].cols()));
  const auto problems = s_.validate(nx_, nu_, ny_);
  if (!problems.empty()) {
    const auto& first = problems.front();
    const auto colon = first.find(": ");
    throw InputError(first.substr(0, colon), colon == std::string::npos ? first : first.substr(colon + 2));
  }
}

void MovingHorizonEstimator::compute_weights() {
  // Stencil depth of each channel, and the sample weights for window positions that lack the
  // states some channels reach back to: W = (R restricted to the usable channels)⁻¹.
  depth_.assign(ny_, 0);
  for (int j = 0; j < S_; ++j)
    for (int i = 0; i < ny_; ++i)
      if (meas_.C[j].row(i).cwiseAbs().maxCoeff() > 0.0) depth_[i] = std::max(depth_[i], j);
  Rinv_.resize(ny_ * S_, ny_);  // S blocks of ny x ny stacked: block k = weight at window position k (k ≥ S−1 full)
  for (int k = 0; k < S_; ++k) {
    std::vector<int> use;
    for (int i = 0; i < ny_; ++i)
      if (depth_[i] <= k) use.push_back(i);
    Eigen::MatrixXd Rs(use.size(), use.size());
    for (std::size_t a = 0; a < use.size(); ++a)
      for (std::size_t b = 0; b < use.size(); ++b) Rs(a, b) = s_.R(use[a], use[b]);
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(ny_, ny_);
    if (!use.empty()) {
      const Eigen::MatrixXd Rsi = Rs.llt().solve(Eigen::MatrixXd::Identity(Rs.rows(), Rs.cols()));
      for (std::size_t a = 0; a < use.size(); ++a)
        for (std::size_t b = 0; b < use.size(); ++b) W(use[a], use[b]) = Rsi(a, b);
    }
    Rinv_.block(k * ny_, 0, ny_, ny_) = W;
  }
  Qinv_ = s_.Q.llt().solve(Eigen::MatrixXd::Identity(nw_, nw_));
  Pinv0_ = Eigen::MatrixXd::Identity(nx_, nx_);
  Pinv_arrival_ =
      s_.arrival_covariance.size() ? s_.arrival_covariance.llt().solve(Eigen::MatrixXd::Identity(nx_, nx_)) : Pinv0_;
}

void MovingHorizonEstimator::build_hessian_pattern() {
  // State blocks (a, b), a ≤ b ≤ a + S − 1, dense (upper triangle on the diagonal), then the
  // dense upper triangle of Q⁻¹ per w_k. Explicit zeros keep the pattern fixed.
  const int ns = (N_ + 1) * nx_;
  std::vector<Eigen::Triplet<double>> tp;
  for (int b = 0; b <= N_; ++b)
    for (int a = std::max(0, b - (S_ - 1)); a <= b; ++a)
      for (int jc = 0; jc < nx_; ++jc)
        for (int ir = 0; ir < nx_; ++ir)
          if (a < b || ir <= jc) tp.emplace_back(a * nx_ + ir, b * nx_ + jc, 0.0);
  for (int k = 0; k < N_; ++k)
    for (int jc = 0; jc < nw_; ++jc)
      for (int ir = 0; ir <= jc; ++ir) tp.emplace_back(ns + k * nw_ + ir, ns + k * nw_ + jc, Qinv_(ir, jc));
  qp_.P.resize(n_, n_);
  qp_.P.setFromTriplets(tp.begin(), tp.end());
  qp_.P.makeCompressed();
}

void MovingHorizonEstimator::build_constraint_pattern() {
  // Dynamics rows x_{k+1} − F_k x_k − G_k w_k = d_k, then identity rows for the bounds.
  const int ns = (N_ + 1) * nx_;
  std::vector<Eigen::Triplet<double>> ta;
  for (int k = 0; k < N_; ++k) {
    const int row = k * nx_;
    for (int i = 0; i < nx_; ++i) {
      ta.emplace_back(row + i, (k + 1) * nx_ + i, 1.0);
      for (int j = 0; j < nx_; ++j) ta.emplace_back(row + i, k * nx_ + j, 0.0);
      for (int j = 0; j < nw_; ++j) ta.emplace_back(row + i, ns + k * nw_ + j, 0.0);
    }
  }
  for (int k = 0; k <= N_; ++k)
    for (int i = 0; i < nx_; ++i) ta.emplace_back(N_ * nx_ + k * nx_ + i, k * nx_ + i, 1.0);
  qp_.A.resize(m_, n_);
  qp_.A.setFromTriplets(ta.begin(), ta.end());
  qp_.A.makeCompressed();
  // Duplicate (row, col) pairs were summed: the diagonal of the F_k block meets no identity
  // (different columns), so the pattern is exactly as listed.
  fx_pos_.resize(static_cast<std::size_t>(N_) * nx_ * nx_);
  g_pos_.resize(static_cast<std::size_t>(N_) * nx_ * nw_);
  for (int k = 0; k < N_; ++k) {
    for (int j = 0; j < nx_; ++j)
      for (int i = 0; i < nx_; ++i) fx_pos_[(k * nx_ + j) * nx_ + i] = value_index(qp_.A, k * nx_ + i, k * nx_ + j);
    for (int j = 0; j < nw_; ++j)
      for (int i = 0; i < nx_; ++i) g_pos_[(k * nw_ + j) * nx_ + i] = value_index(qp_.A, k * nx_ + i, ns + k * nw_ + j);
  }
  qp_.q = Eigen::VectorXd::Zero(n_);
  qp_.l = Eigen::VectorXd::Zero(m_);
  qp_.u = Eigen::VectorXd::Zero(m_);
}

void MovingHorizonEstimator::allocate_window() {
  const int ns = (N_ + 1) * nx_;
  Hd_ = Eigen::MatrixXd::Zero(ns, ns);
  Wk_ = Eigen::MatrixXd::Zero(ny_, ny_);
  CW_ = Eigen::MatrixXd::Zero(nx_, ny_);
  d_ = Eigen::VectorXd::Zero(N_ * nx_);
  X_ = Eigen::MatrixXd::Zero(nx_, N_ + 1);
  W_ = Eigen::MatrixXd::Zero(nw_, N_);
  U_ = Eigen::MatrixXd::Zero(nu_, N_);
  Y_ = Eigen::MatrixXd::Zero(ny_, N_ + 1);
  have_y_.assign(N_ + 1, 0);
  mask_built_.assign(N_ + 1, 0);
  x_prior_ = Eigen::VectorXd::Zero(nx_);
  x_hat_ = x_prior_;
  z_warm_ = Eigen::VectorXd::Zero(n_);
  y_warm_ = Eigen::VectorXd::Zero(m_);
  z_prev_ = z_warm_;
  Fx_ = Eigen::MatrixXd::Zero(nx_, nx_);
  Fu_ = Eigen::MatrixXd::Zero(nx_, nu_);
  fx_ = Eigen::VectorXd::Zero(nx_);
  ww_ = Eigen::VectorXd::Zero(nu_);
  gn_steps_.reserve(s_.gauss_newton_iterations);
}

void MovingHorizonEstimator::setup_solver() {
  linearize_window();
  assemble_hessian();
  fill_vectors();
  // Window rows switch between free and bounded while the window fills and as samples go
  // missing: ADMM keeps every row so that update_bounds never rebuilds its structure.
  SolverConfig solver_config = s_.solver;
  solver_config.admm.drop_free_rows = false;
  solver_ = make_solver(solver_config);
  setup_status_ = solver_->setup(qp_);
  if (setup_status_ != SolveStatus::unsolved)
    throw InputError("estimator.mhe.solver", std::string("QP setup failed: ") + to_string(setup_status_));
}

void MovingHorizonEstimator::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  if (x0.size() != nx_)
    throw InputError("estimator.x0", "expected " + std::to_string(nx_) + " entries, got " + std::to_string(x0.size()));
  if (P0.rows() != nx_ || P0.cols() != nx_ || !spd(P0))
    throw InputError("estimator.P0", "expected a symmetric positive definite " + dims(nx_, nx_) + " matrix");
  Pinv0_ = P0.llt().solve(Eigen::MatrixXd::Identity(nx_, nx_));
  if (s_.arrival_covariance.size() == 0) Pinv_arrival_ = Pinv0_;
  x_prior_ = x0;
  for (int k = 0; k <= N_; ++k) X_.col(k) = x0;
  W_.setZero();
  U_.setZero();
  Y_.setZero();
  std::fill(have_y_.begin(), have_y_.end(), 0);
  count_ = 1;
  slid_ = false;
  built_once_ = false;  // rebuild P (the prior weight may have changed)
  gate_.reset();
  x_hat_ = x0;
  for (int k = 0; k <= N_; ++k) z_warm_.segment(k * nx_, nx_) = x0;
  z_warm_.tail(N_ * nw_).setZero();
  y_warm_.setZero();
  solution_valid_ = false;
  gn_steps_.clear();
}

void MovingHorizonEstimator::predict(const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (u.size() != nu_)
    throw InputError("estimator.u", "expected " + std::to_string(nu_) + " entries, got " + std::to_string(u.size()));
  const int ns = (N_ + 1) * nx_;
  if (count_ < N_ + 1) {
    U_.col(count_ - 1) = u;
    W_.col(count_ - 1).setZero();
    model_->step(X_.col(count_ - 1), u, X_.col(count_));
    have_y_[count_] = 0;
    ++count_;
  } else {
    // Slide: the new first state's prior is the previous estimate of it (smoothed prior).
    x_prior_ = X_.col(1);
    for (int k = 0; k < N_; ++k) {
      X_.col(k) = X_.col(k + 1);
      Y_.col(k) = Y_.col(k + 1);
      have_y_[k] = have_y_[k + 1];
    }
    for (int k = 0; k + 1 < N_; ++k) {
      W_.col(k) = W_.col(k + 1);
      U_.col(k) = U_.col(k + 1);
    }
    W_.col(N_ - 1).setZero();
    U_.col(N_ - 1) = u;
    have_y_[N_] = 0;
    model_->step(X_.col(N_ - 1), u, X_.col(N_));
    slid_ = true;
    // Duals shifted one sample: dynamics rows, then bound rows.
    for (int k = 0; k + 1 < N_; ++k) y_warm_.segment(k * nx_, nx_) = y_warm_.segment((k + 1) * nx_, nx_);
    y_warm_.segment((N_ - 1) * nx_, nx_).setZero();
    const int b0 = N_ * nx_;
    for (int k = 0; k < N_; ++k) y_warm_.segment(b0 + k * nx_, nx_) = y_warm_.segment(b0 + (k + 1) * nx_, nx_);
    y_warm_.segment(b0 + N_ * nx_, nx_).setZero();
  }
  for (int k = 0; k <= N_; ++k) z_warm_.segment(k * nx_, nx_) = X_.col(k);
  for (int k = 0; k < N_; ++k) z_warm_.segment(ns + k * nw_, nw_) = W_.col(k);
  x_hat_ = X_.col(count_ - 1);
}

bool MovingHorizonEstimator::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (y.size() != ny_)
    throw InputError("estimator.y", "expected " + std::to_string(ny_) + " entries, got " + std::to_string(y.size()));
  const GateVerdict v = gate_.screen(y);
  gate_.record(v, y);
  if (v != GateVerdict::accepted) return false;
  Y_.col(count_ - 1) = y;
  have_y_[count_ - 1] = 1;
  solve_window();
  return true;
}

// Hessian of ½ (‖x_0 − x̃_0‖²_{P_x⁻¹} + Σ_k ‖y_k − Σ_j C_j x_{k−j}‖²_{W_k}) over the states:
// block (k−j, k−j') += C_jᵀ W_k C_j'. Written into the value array of P (upper triangle).
void MovingHorizonEstimator::assemble_hessian() {
  Hd_.setZero();
  Hd_.topLeftCorner(nx_, nx_) = slid_ ? Pinv_arrival_ : Pinv0_;
  for (int k = 0; k < count_; ++k) {
    if (!have_y_[k]) continue;
    const auto Wk = Rinv_.block(std::min(k, S_ - 1) * ny_, 0, ny_, ny_);
    for (int j = 0; j < S_ && k - j >= 0; ++j) {
      CW_.noalias() = meas_.C[j].transpose() * Wk;
      for (int jp = 0; jp < S_ && k - jp >= 0; ++jp)
        Hd_.block((k - j) * nx_, (k - jp) * nx_, nx_, nx_).noalias() += CW_ * meas_.C[jp];
    }
  }
  const int ns = (N_ + 1) * nx_;
  const int* outer = qp_.P.outerIndexPtr();
  const int* inner = qp_.P.innerIndexPtr();
  double* val = qp_.P.valuePtr();
  for (int c = 0; c < ns; ++c)
    for (int p = outer[c]; p < outer[c + 1]; ++p) val[p] = Hd_(inner[p], c);
  for (int k = 0; k <= N_; ++k) mask_built_[k] = (k < count_) ? have_y_[k] : 0;
  arrival_built_ = slid_;
  built_once_ = true;
}

// x_{k+1} ≈ f(x̄_k, ū_k) + F_k (x_k − x̄_k) + G_k (w_k − w̄_k), ū_k = u_k + w̄_k for input noise:
// A values −F_k, −G_k and d_k = f(x̄_k, ū_k) − F_k x̄_k − G_k w̄_k.
void MovingHorizonEstimator::linearize_window() {
  double* val = qp_.A.valuePtr();
  for (int k = 0; k < N_; ++k) {
    const bool input_noise = s_.noise == MheNoise::input;
    ww_ = U_.col(k);
    if (input_noise) ww_ += W_.col(k);
    model_->jacobians(X_.col(k), ww_, Fx_, Fu_);
    model_->step(X_.col(k), ww_, fx_);
    auto dk = d_.segment(k * nx_, nx_);
    dk = fx_;
    dk.noalias() -= Fx_ * X_.col(k);
    if (input_noise) dk.noalias() -= Fu_ * W_.col(k);
    for (int j = 0; j < nx_; ++j)
      for (int i = 0; i < nx_; ++i) val[fx_pos_[(k * nx_ + j) * nx_ + i]] = -Fx_(i, j);
    for (int j = 0; j < nw_; ++j)
      for (int i = 0; i < nx_; ++i)
        val[g_pos_[(k * nw_ + j) * nx_ + i]] = input_noise ? -Fu_(i, j) : (i == j ? -1.0 : 0.0);
  }
}

void MovingHorizonEstimator::fill_vectors() {
  qp_.q.setZero();
  const Eigen::MatrixXd& Pinv = slid_ ? Pinv_arrival_ : Pinv0_;
  qp_.q.head(nx_).noalias() = -Pinv * x_prior_;
  for (int k = 0; k < count_; ++k) {
    if (!have_y_[k]) continue;
    const auto Wk = Rinv_.block(std::min(k, S_ - 1) * ny_, 0, ny_, ny_);
    for (int j = 0; j < S_ && k - j >= 0; ++j) {
      CW_.noalias() = meas_.C[j].transpose() * Wk;
      qp_.q.segment((k - j) * nx_, nx_).noalias() -= CW_ * Y_.col(k);
    }
  }
  qp_.l.head(N_ * nx_) = d_;
  qp_.u.head(N_ * nx_) = d_;
  const bool lo = s_.x_min.size() == nx_, hi = s_.x_max.size() == nx_;
  for (int k = 0; k <= N_; ++k) {
    auto l = qp_.l.segment(N_ * nx_ + k * nx_, nx_);
    auto u = qp_.u.segment(N_ * nx_ + k * nx_, nx_);
    // Extrapolated positions (not yet sampled) stay unbounded so they cannot pull on the rest.
    const bool real = k < count_;
    for (int i = 0; i < nx_; ++i) {
      l(i) = (real && lo) ? std::max(s_.x_min(i), -kOpen) : -kOpen;
      u(i) = (real && hi) ? std::min(s_.x_max(i), kOpen) : kOpen;
    }
  }
}

bool MovingHorizonEstimator::solve_window() {
  bool dirty = false;
  if (!built_once_ || arrival_built_ != slid_) dirty = true;
  for (int k = 0; k <= N_ && !dirty; ++k)
    if (mask_built_[k] != ((k < count_) ? have_y_[k] : 0)) dirty = true;
  if (dirty) assemble_hessian();
  gn_steps_.clear();
  last_iterations_ = 0;
  const int ns = (N_ + 1) * nx_;
  bool ok = true;
  for (int it = 0; it < s_.gauss_newton_iterations; ++it) {
    linearize_window();
    if (!model_->is_linear()) dirty = true;
    if (dirty) {
      solver_->update_matrices(qp_.P, qp_.A);
      ++matrix_updates_;
      dirty = false;
    }
    fill_vectors();
    solver_->update_q(qp_.q);
    solver_->update_bounds(qp_.l, qp_.u);
    solver_->warm_start(z_warm_, y_warm_);
    const QpResult& r = solver_->solve();
    last_iterations_ += r.iterations;
    if (!is_success(r.status)) {
      ok = false;
      ++failed_solves_;
      break;
    }
    gn_steps_.push_back((r.x - z_warm_).cwiseAbs().maxCoeff());
    z_warm_ = r.x;
    y_warm_ = r.y;
    for (int k = 0; k <= N_; ++k) X_.col(k) = r.x.segment(k * nx_, nx_);
    for (int k = 0; k < N_; ++k) W_.col(k) = r.x.segment(ns + k * nw_, nw_);
  }
  solution_valid_ = ok;
  x_hat_ = X_.col(count_ - 1);
  return ok;
}

}  // namespace mpc
