// Active set: setup (the condensed QP checked against the MPC problem's sparse one, H = L Lᵀ),
// matrix updates, the warm start's working set, and the result in the sparse layout with the
// equality rows' multipliers from the backward recursion; the settings.
#include <algorithm>
#include <cmath>

#include "active_set_solver.hpp"
#include "mpc/common/error.hpp"
#include "mpc/linalg/dense_mv.hpp"

namespace mpc::detail::active_set {

namespace {

/// Same values and pattern (up to explicit zeros) within a relative tolerance.
bool same_matrix(const SparseMatrix& X, const SparseMatrix& Y) {
  if (X.rows() != Y.rows() || X.cols() != Y.cols()) return false;
  const SparseMatrix D = X - Y;
  double scale = 1.0;
  for (int k = 0; k < Y.nonZeros(); ++k) scale = std::max(scale, std::abs(Y.valuePtr()[k]));
  for (int k = 0; k < D.nonZeros(); ++k)
    if (!(std::abs(D.valuePtr()[k]) <= 1e-12 * scale)) return false;
  return true;
}

/// Every stage block of P (given as its upper triangle) positive semidefinite: Q_k on q_0..q_N
/// (QN the last) and R_k on u_0..u_{N-1}, by the weights' own test.
bool stage_blocks_convex(const SparseMatrix& P_upper, const SparseLayout& L) {
  Eigen::MatrixXd W;
  auto convex = [&](int start, int size) {
    W.setZero(size, size);
    for (int j = 0; j < size; ++j) {
      for (SparseMatrix::InnerIterator it(P_upper, start + j); it; ++it) {
        const auto i = static_cast<int>(it.row()) - start;
        if (i >= 0 && i < size) W(i, j) = W(j, i) = it.value();
      }
    }
    return weight_positive_semidefinite(W);
  };
  for (int k = 0; k <= L.N; ++k)
    if (!convex(L.state(k), L.nx)) return false;
  for (int k = 0; k < L.N; ++k)
    if (!convex(L.input(k), L.nu)) return false;
  return true;
}

}  // namespace

void ActiveSetSolver::allocate() {
  nv_ = cqp_.num_variables();
  mg_ = cqp_.num_general();
  const SparseLayout& L = cqp_.layout();
  Gt_ = cqp_.G().transpose();
  g_inv_norm_.resize(mg_);
  for (int i = 0; i < mg_; ++i) {
    const double norm = Gt_.col(i).norm();
    g_inv_norm_(i) = norm > 0.0 ? 1.0 / norm : 0.0;
  }
  // Row r of G is the state row (k, i) of Γ: nonzero only in its first k nu columns.
  g_len_.assign(static_cast<std::size_t>(mg_), 0);
  g_state_.assign(static_cast<std::size_t>(mg_), 0);
  for (int r = 0; r < mg_; ++r) {
    const int srow = cqp_.general_rows()[static_cast<std::size_t>(r)] - L.state_bound_row(1);  // (k-1) nx + i
    g_state_[static_cast<std::size_t>(r)] = srow;
    g_len_[static_cast<std::size_t>(r)] = (srow / L.nx + 1) * L.nu;
  }
  At_ = cqp_.A().transpose();
  Bt_ = cqp_.B().transpose();
  sim_.resize(L.N * L.nx);
  rot_c_.resize(nv_);
  rot_s_.resize(nv_);
  {
    // Multiply–adds of one G x: the recursion N (nx² + nx nu) against the stored rows' prefixes.
    double dense = 0.0;
    for (const int len : g_len_) dense += len;
    const double rec = static_cast<double>(L.N) * (L.nx * L.nx + L.nx * L.nu);
    g_by_dynamics_ = rec < dense;
  }
  J0_.resize(nv_, nv_);
  J_.resize(nv_, nv_);
  R_ = Eigen::MatrixXd::Zero(nv_, nv_);
  active_.assign(static_cast<std::size_t>(nv_), -1);
  side_.assign(static_cast<std::size_t>(nv_), 0);
  in_set_.assign(static_cast<std::size_t>(nv_ + mg_), 0);
  nact_ = 0;
  u_ = Eigen::VectorXd::Zero(nv_);
  x_ = Eigen::VectorXd::Zero(nv_);
  w_.resize(nv_);
  t_.resize(nv_);
  d_.resize(nv_);
  z_.resize(nv_);
  r_.resize(nv_);
  Gx_ = Eigen::VectorXd::Zero(mg_);
  gx_current_ = false;
  qs_ = Eigen::VectorXd::Zero(L.n());
  ls_ = Eigen::VectorXd::Zero(L.m());
  us_ = Eigen::VectorXd::Zero(L.m());
  lam_.resize(L.nx);
  wq_.resize(L.nx);
  tmp_.resize(std::max(L.nx, L.nu));
  res_.resize(L.nu);
  result_.x = Eigen::VectorXd::Zero(L.n());
  result_.y = Eigen::VectorXd::Zero(L.m());
  result_.primal_infeasibility_certificate = Eigen::VectorXd::Zero(L.m());
  result_.dual_infeasibility_certificate = Eigen::VectorXd::Zero(L.n());
}

bool ActiveSetSolver::factor() {
  Eigen::MatrixXd H = cqp_.H();
  info_as_.regularization = 0.0;
  Eigen::LLT<Eigen::MatrixXd> llt(H);
  bool ok = llt.info() == Eigen::Success;
  if (ok) {
    const Eigen::MatrixXd& Lm = llt.matrixLLT();
    const double max_h = H.diagonal().maxCoeff();
    for (int i = 0; i < nv_; ++i) ok = ok && Lm(i, i) * Lm(i, i) > 1e-12 * max_h;
  }
  if (!ok) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, Eigen::EigenvaluesOnly);
    const double lmin = eig.eigenvalues().minCoeff(), lmax = std::max(1.0, eig.eigenvalues().maxCoeff());
    if (lmin < -1e-9 * lmax) return false;
    info_as_.regularization = 1e-10 * lmax;
    H.diagonal().array() += info_as_.regularization;
    llt.compute(H);
    if (llt.info() != Eigen::Success) return false;
  }
  const Eigen::MatrixXd Linv = llt.matrixL().solve(Eigen::MatrixXd::Identity(nv_, nv_));
  J0_ = Linv.transpose();
  return true;
}

SolveStatus ActiveSetSolver::setup(const Qp& qp) {
  have_set_ = false;
  warm_set_pending_ = false;
  const SparseLayout& L = cqp_.layout();
  if (!begin_setup(qp, L.n(), L.m())) return setup_status_;
  if (qp.n() != L.n() || qp.m() != L.m() || !settings_.validate().empty()) return end_setup(SolveStatus::invalid_input);
  // A P that is not convex is refused as such before it is compared with this problem's.
  if (!stage_blocks_convex(qp.P, L)) return end_setup(SolveStatus::non_convex);
  if (!same_matrix(qp.P, expected_P_) || !same_matrix(qp.A, expected_A_)) return end_setup(SolveStatus::invalid_input);
  if (!factor()) return end_setup(SolveStatus::non_convex);
  update_q(qp.q);
  update_bounds(qp.l, qp.u);
  end_setup(SolveStatus::unsolved);
  reset_working_set();
  return setup_status_;
}

bool ActiveSetSolver::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  // Read Q, QN, R and the model's A, B back from the sparse-layout matrices; accept them only
  // if the QP they make is exactly the one given (same layout, stage-invariant blocks).
  const SparseLayout& L = cqp_.layout();
  if (P_upper.rows() != L.n() || P_upper.cols() != L.n() || A.rows() != L.m() || A.cols() != L.n()) return false;
  // Values the next solve refuses (the problem is kept until good ones come).
  if (!check_matrix_values(P_upper, A)) return true;
  if (!stage_blocks_convex(P_upper, L)) {
    setup_status_ = SolveStatus::non_convex;
    return true;
  }
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(P_upper);
  const Eigen::MatrixXd P = Pu.selfadjointView<Eigen::Upper>();
  const Eigen::MatrixXd Ad = Eigen::MatrixXd(A);
  MpcProblem p = cqp_.problem();
  p.Q = P.block(L.state(0), L.state(0), L.nx, L.nx);
  p.QN = P.block(L.state(L.N), L.state(L.N), L.nx, L.nx);
  p.R = P.block(L.input(0), L.input(0), L.nu, L.nu);
  p.model.A = -Ad.block(L.nx, L.state(0), L.nx, L.nx);
  p.model.B = -Ad.block(L.nx, L.input(0), L.nx, L.nu);
  try {
    const QpBuilder builder(p);
    if (!same_matrix(P_upper, builder.qp().P) || !same_matrix(A, builder.qp().A)) return false;
    CondensedQp fresh(p);
    // Keep the current step data (linear cost, x̂, offsets and bounds).
    fresh.update_linear(qs_);
    fresh.update_bounds_from_sparse(ls_, us_);
    cqp_ = std::move(fresh);
  } catch (const InputError&) {
    return false;
  }
  expected_P_ = P_upper;
  expected_A_ = A;
  const Eigen::VectorXd qs = qs_, ls = ls_, us = us_;
  allocate();
  qs_ = qs;
  ls_ = ls;
  us_ = us;
  setup_status_ = factor() ? SolveStatus::unsolved : SolveStatus::non_convex;
  have_set_ = false;
  reset_working_set();
  return true;
}

void ActiveSetSolver::reset_working_set() {
  for (int j = 0; j < nact_; ++j) in_set_[static_cast<std::size_t>(active_[static_cast<std::size_t>(j)])] = 0;
  nact_ = 0;
  J_ = J0_;
  have_set_ = true;
}

void ActiveSetSolver::warm_start(const Eigen::Ref<const Eigen::VectorXd>& x,
                                 const Eigen::Ref<const Eigen::VectorXd>& y) {
  // The working set is guessed from the signs of y on the bound rows (x is implied by it);
  // constraints whose normals depend on earlier ones are skipped.
  (void)x;
  if (!ready() || y.size() != cqp_.layout().m()) return;
  reset_working_set();
  const SparseLayout& L = cqp_.layout();
  for (int c = 0; c < nv_ + mg_ && nact_ < nv_; ++c) {
    const int row = c < nv_ ? L.input_bound_row(0) + c : cqp_.general_rows()[static_cast<std::size_t>(c - nv_)];
    const double yi = y(row);
    if (yi == 0.0) continue;
    const int side = yi > 0 ? -1 : +1;
    if (side > 0 ? !finite_lower(lower(c)) : !finite_upper(upper(c))) continue;
    compute_d(c, side);
    const double zn = d_.tail(nv_ - nact_).squaredNorm();
    if (zn <= kDependency * d_.squaredNorm()) continue;
    add_constraint(c, side, 0.0, false);
  }
  warm_set_pending_ = true;
}

void ActiveSetSolver::record_change(int changes, double violation, double step, const char* event) {
  if (!recording()) return;
  IterationRecord r;
  r.iteration = changes;
  r.primal_residual = violation;
  r.step = step;
  r.active = nact_;
  r.event = event;
  record(r);
}

void ActiveSetSolver::finish(SolveStatus status, int changes) {
  info_as_.working_set_size = nact_;
  cqp_.expand(x_, result_.x);
  // Primal residual: violation of the boxes and general rows (the equality rows hold by
  // construction of the expanded states).
  if (!gx_current_) compute_gx();
  double prim = 0.0;
  for (int c = 0; c < nv_ + mg_; ++c) {
    const double v = value(c);
    prim = std::max(prim, std::max(lower(c) - v, v - upper(c)));
  }
  result_.primal_residual = prim;
  recover_dual(false);
  if (certificate_set_) result_.primal_infeasibility_certificate.setZero();
  certificate_set_ = false;
  if (status == SolveStatus::primal_infeasible && infeasible_p_ >= 0) {
    recover_dual(true);
    const double norm = result_.primal_infeasibility_certificate.lpNorm<Eigen::Infinity>();
    if (norm > 0.0) result_.primal_infeasibility_certificate /= norm;
    certificate_set_ = true;
  }
  have_set_ = true;
  end_solve(status, changes);
}

void ActiveSetSolver::recover_dual(bool homogeneous) {
  // Bound rows: y = −σ u for W (OSQP signs), zero elsewhere. Then
  //   y_N = −(QN q_N + q_N + z_N),  y_k = Aᵀ y_{k+1} − (Q q_k + q_k + z_k),  z_0 = 0,
  // and the input rows R u_k + q_u,k − Bᵀ y_{k+1} + w_k are the remaining dual residual.
  // homogeneous = true writes the infeasibility certificate instead: P = 0, q = 0 and the bound
  // rows Σ μ_i n_i = 0 with μ_p = 1, μ_W = −r (δy_i = −σ_i μ_i).
  const SparseLayout& L = cqp_.layout();
  const int nx = L.nx, nu = L.nu, N = L.N;
  const MpcProblem& pb = cqp_.problem();
  Eigen::VectorXd& yv = homogeneous ? result_.primal_infeasibility_certificate : result_.y;
  double* y = yv.data();
  const double* x = result_.x.data();
  const double* qs = qs_.data();
  yv.segment(L.state_bound_row(1), N * nx + nv_).setZero();
  auto row_of = [&](int c) {
    return c < nv_ ? L.input_bound_row(0) + c : cqp_.general_rows()[static_cast<std::size_t>(c - nv_)];
  };
  if (!homogeneous) {
    for (int j = 0; j < nact_; ++j)
      y[row_of(active_[static_cast<std::size_t>(j)])] = -side_[static_cast<std::size_t>(j)] * u_(j);
  } else {
    y[row_of(infeasible_p_)] = -infeasible_side_;
    for (int j = 0; j < nact_ && !infeasible_alone_; ++j)
      y[row_of(active_[static_cast<std::size_t>(j)])] = side_[static_cast<std::size_t>(j)] * r_(j);
  }
  double* lam = lam_.data();
  double* wq = wq_.data();
  double* tmp = tmp_.data();
  double* res = res_.data();
  double obj = 0.0, dual = 0.0;
  for (int k = N; k >= 0; --k) {
    const double* xk = x + L.state(k);
    const double* qk = qs + L.state(k);
    if (homogeneous) {
      for (int i = 0; i < nx; ++i) lam[i] = 0.0;
    } else {
      mv(k < N ? pb.Q : pb.QN, xk, wq);  // symmetric
      for (int i = 0; i < nx; ++i) {
        obj += xk[i] * (0.5 * wq[i] + qk[i]);
        lam[i] = -wq[i] - qk[i];
      }
    }
    if (k >= 1) {
      const double* zk = y + L.state_bound_row(k);
      for (int i = 0; i < nx; ++i) lam[i] -= zk[i];
    }
    if (k < N) {
      const double* y_next = y + (k + 1) * nx;
      mv(At_, y_next, tmp);  // Aᵀ y_{k+1}
      for (int i = 0; i < nx; ++i) lam[i] += tmp[i];
      if (!homogeneous) {
        const double* uk = x + L.input(k);
        const double* quk = qs + L.input(k);
        const double* wk = y + L.input_bound_row(k);
        mv(pb.R, uk, res);  // symmetric
        for (int i = 0; i < nu; ++i) {
          obj += uk[i] * (0.5 * res[i] + quk[i]);
          res[i] += quk[i] + wk[i];
        }
        mv(Bt_, y_next, tmp);  // Bᵀ y_{k+1}
        for (int i = 0; i < nu; ++i) dual = std::max(dual, std::abs(res[i] - tmp[i]));
      }
    }
    for (int i = 0; i < nx; ++i) y[k * nx + i] = lam[i];
  }
  if (!homogeneous) {
    result_.objective = obj;
    result_.dual_residual = dual;
  }
}

}  // namespace mpc::detail::active_set

namespace mpc {

std::vector<std::string> ActiveSetSettings::validate() const {
  detail::SettingsCheck c("active_set");
  c.at_least("max_iter", max_iter, 1);
  c.positive("tolerance", tolerance);
  c.require(time_limit >= 0.0, "time_limit", "must be >= 0 (0 = none)", time_limit);
  return std::move(c).messages();
}

std::unique_ptr<QpSolver> make_active_set_solver(const MpcProblem& problem, const ActiveSetSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  return std::make_unique<detail::active_set::ActiveSetSolver>(problem, settings);
}

}  // namespace mpc
