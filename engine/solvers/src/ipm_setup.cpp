// Interior point setup: row types and finite sides, the Ruiz equilibration, the pattern of the
// reduced KKT matrix (fixed, analysed once) and the convexity check of P; the updates of q, l, u
// and of P and A values; the settings.
#include <algorithm>
#include <cmath>

#include "ipm_solver.hpp"
#include "ruiz.hpp"

namespace mpc::detail::ipm {

SolveStatus IpmSolver::setup(const Qp& qp) {
  if (!begin_setup(qp, qp.n(), qp.m())) return setup_status_;
  qp_ = qp;
  const int n = n_;
  const int m = m_;
  const int nk = n + m;
  const auto um = static_cast<std::size_t>(m);

  row_type_.assign(um, RowType::inequality);
  has_l_.assign(um, 0);
  has_u_.assign(um, 0);
  b_s_ = Eigen::VectorXd::Zero(m);
  P_scaled_ = qp_.P;
  A_scaled_ = qp_.A;
  q_s_ = Eigen::VectorXd::Zero(n);
  l_s_ = Eigen::VectorXd::Zero(m);
  u_s_ = Eigen::VectorXd::Zero(m);
  D_ = Eigen::VectorXd::Ones(n);
  E_ = Eigen::VectorXd::Ones(m);
  col_norm_ = Eigen::VectorXd::Zero(nk);
  classify_rows();
  compute_scaling();
  scale_q();
  scale_bounds();

  // Pattern of K (P̄, Ā values: fill_matrix_values; the diagonal: set_kkt_diagonal).
  K_.build(qp_.P, qp_.A);
  pdiag_ = Eigen::VectorXd::Zero(n);
  fill_matrix_values();
  kkt_.analyze(K_.K);
  p_check_.analyze(K_.P_block);
  if (settings_.polish) {
    K_polish_ = K_.K;
    polish_values_.assign(static_cast<std::size_t>(K_.K.nonZeros()), 0.0);
    polish_rhs_ = Eigen::VectorXd::Zero(nk);
    polish_sol_ = Eigen::VectorXd::Zero(nk);
    polish_best_ = Eigen::VectorXd::Zero(nk);
    keep_x_ = Eigen::VectorXd::Zero(n);
    keep_y_ = Eigen::VectorXd::Zero(m);
  }

  // Workspace.
  auto zn = [n]() { return Eigen::VectorXd::Zero(n); };
  auto zm = [m]() { return Eigen::VectorXd::Zero(m); };
  x_ = zn();
  xi_ = zn();
  dx_ = zn();
  F1_ = zn();
  Px_ = zn();
  Aty_ = zn();
  rd_ = zn();
  y_ = zm();
  zl_ = zm();
  zu_ = zm();
  sl_ = zm();
  su_ = zm();
  lam_ = zm();
  nul_ = zm();
  nuu_ = zm();
  dy_ = zm();
  dzl_ = zm();
  dzu_ = zm();
  dsl_ = zm();
  dsu_ = zm();
  corr_l_ = zm();
  corr_u_ = zm();
  wl_ = zm();
  wu_ = zm();
  W_ = zm();
  F2_ = zm();
  F3_ = zm();
  F4_ = zm();
  gl_ = zm();
  gu_ = zm();
  Ax_ = zm();
  rhs_ = Eigen::VectorXd::Zero(nk);
  sol_ = Eigen::VectorXd::Zero(nk);
  kres_ = Eigen::VectorXd::Zero(nk);
  kd_ = Eigen::VectorXd::Zero(nk);
  xu_ = zn();
  Pxu_ = zn();
  Atyu_ = zn();
  yu_ = zm();
  Axu_ = zm();
  cert_y_ = zm();
  cert_x_ = zn();
  cert_Ax_ = zm();
  cert_Px_ = zn();
  cert_Aty_ = zn();

  check_convexity();
  return end_setup(convex_ ? SolveStatus::unsolved : SolveStatus::non_convex);
}

void IpmSolver::classify_rows() {
  n_sides_ = 0;
  for (int i = 0; i < m_; ++i) {
    const double li = qp_.l[i];
    const double ui = qp_.u[i];
    if (!qp_bounds_ok(li, ui)) {  // refused by the next solve (bounds_valid_)
      row_type_[i] = RowType::free_row;
      has_l_[i] = has_u_[i] = 0;
      continue;
    }
    const bool l_fin = li > -kInfinity;
    const bool u_fin = ui < kInfinity;
    has_l_[i] = has_u_[i] = 0;
    if (!l_fin && !u_fin) {
      row_type_[i] = RowType::free_row;
    } else if (l_fin && u_fin && ui - li <= kEqualityTolerance * std::max({1.0, std::abs(li), std::abs(ui)})) {
      row_type_[i] = RowType::equality;
    } else {
      row_type_[i] = RowType::inequality;
      has_l_[i] = l_fin ? 1 : 0;
      has_u_[i] = u_fin ? 1 : 0;
      n_sides_ += has_l_[i] + has_u_[i];
    }
  }
}

void IpmSolver::compute_scaling() {
  ruiz_equilibrate(qp_.P, qp_.A, qp_.q, settings_.scaling_iterations, settings_.scale_cost, P_scaled_, A_scaled_, D_,
                   E_, c_, col_norm_);
}

void IpmSolver::scale_q() {
  for (int j = 0; j < n_; ++j) q_s_[j] = c_ * D_[j] * qp_.q[j];
}

void IpmSolver::scale_bounds() {
  for (int i = 0; i < m_; ++i) {
    l_s_[i] = qp_.l[i] <= -kInfinity ? -kInfinity : E_[i] * qp_.l[i];
    u_s_[i] = qp_.u[i] >= kInfinity ? kInfinity : E_[i] * qp_.u[i];
    b_s_[i] = row_type_[i] == RowType::equality ? 0.5 * (l_s_[i] + u_s_[i]) : 0.0;
  }
}

void IpmSolver::fill_matrix_values() {
  double* k_values = K_.values();
  const double* p_val = P_scaled_.valuePtr();
  const int* p_row = P_scaled_.innerIndexPtr();
  const double* a_val = A_scaled_.valuePtr();
  pdiag_.setZero();
  for (std::size_t p = 0; p < K_.p_slot.size(); ++p) {
    if (K_.p_diagonal[p]) {
      pdiag_[p_row[p]] = p_val[p];
    } else {
      k_values[K_.p_slot[p]] = p_val[p];
    }
  }
  for (std::size_t p = 0; p < K_.a_slot.size(); ++p) k_values[K_.a_slot[p]] = a_val[p];
}

void IpmSolver::check_convexity() {
  // P̄ + σI with σ small against P̄'s diagonal: every pivot positive iff P̄ + σI ≻ 0.
  double max_diag = 1.0;
  for (int j = 0; j < n_; ++j) max_diag = std::max(max_diag, std::abs(pdiag_[j]));
  double* k_values = K_.values();
  const double shift = kConvexityShift * max_diag;
  for (int j = 0; j < n_; ++j) k_values[K_.diag[j]] = pdiag_[j] + shift;
  convex_ = n_ == 0 || (p_check_.factor(k_values) && p_check_.positive_pivots() == n_);
}

void IpmSolver::update_q(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!accepts_data()) return;
  check_q_size(q);
  qp_.q = q;
  q_valid_ = all_qp_finite(qp_.q);
  scale_q();
}

void IpmSolver::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!accepts_data()) return;
  check_bounds_size(l, u);
  qp_.l = l;
  qp_.u = u;
  bounds_valid_ = all_bounds_ok(qp_.l, qp_.u);
  classify_rows();
  scale_bounds();
}

bool IpmSolver::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (!accepts_data()) return false;
  if (!take_matrix_values(P_upper, A, qp_)) return false;
  if (!matrices_valid_) return true;
  compute_scaling();
  scale_q();
  scale_bounds();
  fill_matrix_values();
  check_convexity();
  have_solution_ = false;  // the stored iterate is in the old scaling
  setup_status_ = convex_ ? SolveStatus::unsolved : SolveStatus::non_convex;
  return true;
}

}  // namespace mpc::detail::ipm

namespace mpc {

std::vector<std::string> IpmSettings::validate() const {
  detail::SettingsCheck c("ipm");
  c.non_negative("eps_abs", eps_abs);
  c.non_negative("eps_rel", eps_rel);
  if (eps_abs == 0.0 && eps_rel == 0.0) c.fail("eps_abs", "eps_abs and eps_rel must not both be 0");
  c.positive("eps_prim_inf", eps_prim_inf);
  c.positive("eps_dual_inf", eps_dual_inf);
  c.at_least("max_iter", max_iter, 1);
  c.require(time_limit >= 0.0, "time_limit", "must be >= 0 (0 = none)", time_limit);
  c.positive("rho_init", rho_init);
  c.positive("delta_init", delta_init);
  c.require(reg_limit > 0.0 && std::isfinite(reg_limit) && !(reg_limit > rho_init) && !(reg_limit > delta_init),
            "reg_limit", "must be > 0 and <= rho_init, delta_init", reg_limit);
  c.require(reg_finetune_limit > 0.0 && std::isfinite(reg_finetune_limit) && !(reg_finetune_limit > reg_limit),
            "reg_finetune_limit", "must be > 0 and <= reg_limit", reg_finetune_limit);
  c.require(step_fraction > 0.0 && step_fraction <= 1.0, "step_fraction", "must be in (0, 1]", step_fraction);
  c.at_least("max_refinement", max_refinement, 0);
  c.at_least("max_factor_retries", max_factor_retries, 0);
  c.at_least("scaling_iterations", scaling_iterations, 0);
  c.positive("warm_start_mu", warm_start_mu);
  return std::move(c).messages();
}

std::unique_ptr<QpSolver> make_ipm_solver(const IpmSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  return std::make_unique<detail::ipm::IpmSolver>(settings);
}

}  // namespace mpc
