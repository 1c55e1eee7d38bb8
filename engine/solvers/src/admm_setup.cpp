// ADMM setup: the kept rows (those not free on both sides), the Ruiz equilibration, the KKT
// matrix K = [P̄ + σI, Āᵀ; Ā, −R⁻¹] on its fixed pattern and its factorization (sparse LDLᵀ, or
// with the MPC stage layout the block Cholesky of the reduced system, stage_kkt.hpp), the
// updates of q, l, u and of P and A values, and the settings.
#include <algorithm>
#include <cmath>

#include "admm_solver.hpp"
#include "ruiz.hpp"

namespace mpc::detail::admm {

namespace {

RowType classify(double l, double u) {
  if (l <= -kInfinity && u >= kInfinity) return RowType::free_row;
  if (u - l <= kEqualityTolerance) return RowType::equality;
  return RowType::inequality;
}

}  // namespace

SolveStatus AdmmSolver::setup(const Qp& qp) {
  factor_ok_ = false;
  data_updated_ = false;
  if (!begin_setup(qp, qp.n(), qp.m())) return setup_status_;
  qp_ = qp;
  rho_ = settings_.rho;
  shift_x_ = Eigen::VectorXd::Zero(n_);
  shift_y_ = Eigen::VectorXd::Zero(m_);
  build_structure();
  return end_setup(factor_status());
}

void AdmmSolver::build_structure() {
  keep_rows();
  equilibrate();
  analyze_kkt();
  classify_rows();
  allocate_iterates();
  allocate_anderson();
  allocate_polish();
  factor();
}

void AdmmSolver::keep_rows() {
  const int n = n_;
  // Kept rows and A_k (rows of a CSC column stay sorted: row_slot_ is increasing).
  kept_.clear();
  row_slot_.assign(static_cast<std::size_t>(m_), -1);
  for (int i = 0; i < m_; ++i) {
    if (settings_.drop_free_rows && classify(qp_.l[i], qp_.u[i]) == RowType::free_row) continue;
    row_slot_[i] = static_cast<int>(kept_.size());
    kept_.push_back(i);
  }
  mk_ = static_cast<int>(kept_.size());
  const int m = mk_;
  {
    const int* ao = qp_.A.outerIndexPtr();
    const int* ai = qp_.A.innerIndexPtr();
    const double* av = qp_.A.valuePtr();
    std::vector<int> outer(static_cast<std::size_t>(n) + 1, 0);
    std::vector<int> inner;
    std::vector<double> values;
    a_to_ak_.assign(static_cast<std::size_t>(ao[n]), -1);
    for (int j = 0; j < n; ++j) {
      outer[j] = static_cast<int>(inner.size());
      for (int p = ao[j]; p < ao[j + 1]; ++p) {
        const int s = row_slot_[ai[p]];
        if (s < 0) continue;
        a_to_ak_[p] = static_cast<int>(inner.size());
        inner.push_back(s);
        values.push_back(av[p]);
      }
    }
    outer[n] = static_cast<int>(inner.size());
    Ak_ = Eigen::Map<const SparseMatrix>(m, n, outer[n], outer.data(), inner.data(), values.data());
    Ak_.makeCompressed();
  }
  lk_ = Eigen::VectorXd::Zero(m);
  uk_ = Eigen::VectorXd::Zero(m);
}

void AdmmSolver::equilibrate() {
  const int n = n_, m = mk_;
  P_scaled_ = qp_.P;
  A_scaled_ = Ak_;
  q_scaled_ = Eigen::VectorXd::Zero(n);
  l_scaled_ = Eigen::VectorXd::Zero(m);
  u_scaled_ = Eigen::VectorXd::Zero(m);
  D_ = Eigen::VectorXd::Ones(n);
  E_ = Eigen::VectorXd::Ones(m);
  D_inv_ = Eigen::VectorXd::Ones(n);
  E_inv_ = Eigen::VectorXd::Ones(m);
  col_norm_ = Eigen::VectorXd::Zero(n + m);
  compute_scaling();
  scale_q();
  scale_bounds();
}

void AdmmSolver::analyze_kkt() {
  const int n = n_;
  // K's pattern from P and A_k (its value slots: fill_kkt_values, set_rho_vector).
  K_.build(qp_.P, Ak_);
  fill_kkt_values();
  use_stage_ = has_layout_ && layout_.nx + layout_.nu >= settings_.stage_solver_min_block && layout_.n() == n &&
               layout_.m() == m_ && stage_kkt_.analyze(layout_, P_scaled_, A_scaled_);
  if (!use_stage_) kkt_.analyze(K_.K);
  p_check_.analyze(K_.P_block);
}

void AdmmSolver::classify_rows() {
  const int m = mk_;
  row_type_.assign(static_cast<std::size_t>(m), RowType::inequality);
  for (int i = 0; i < m; ++i) row_type_[i] = classify(lk_[i], uk_[i]);
  rho_vec_.resize(m);
  rho_inv_.resize(m);
  set_rho_vector();
  row_class_.assign(static_cast<std::size_t>(m), 0);
  set_stage_rows();
}

void AdmmSolver::allocate_iterates() {
  const int n = n_, m = mk_;
  x_ = Eigen::VectorXd::Zero(n);
  z_ = Eigen::VectorXd::Zero(m);
  y_ = Eigen::VectorXd::Zero(m);
  xu_ = Eigen::VectorXd::Zero(n);
  zu_ = Eigen::VectorXd::Zero(m);
  yu_ = Eigen::VectorXd::Zero(m);
  x_prev_ = Eigen::VectorXd::Zero(n);
  z_prev_ = Eigen::VectorXd::Zero(m);
  y_prev_ = Eigen::VectorXd::Zero(m);
  rhs_ = Eigen::VectorXd::Zero(n + m);
  Ax_ = Eigen::VectorXd::Zero(m);
  Px_ = Eigen::VectorXd::Zero(n);
  Aty_ = Eigen::VectorXd::Zero(n);
  dx_ = Eigen::VectorXd::Zero(n);
  dy_ = Eigen::VectorXd::Zero(m);
  dy_support_ = Eigen::VectorXd::Zero(m);
  Pdx_ = Eigen::VectorXd::Zero(n);
  Adx_ = Eigen::VectorXd::Zero(m);
  Atdy_ = Eigen::VectorXd::Zero(n);
  have_solution_ = false;
}

void AdmmSolver::allocate_anderson() {
  const int n = n_, m = mk_;
  const int mem = settings_.anderson_memory;
  aa_dim_ = mem > 0 ? n + 2 * m : 0;
  aa_s_ = Eigen::VectorXd::Zero(aa_dim_);
  aa_g_ = Eigen::VectorXd::Zero(aa_dim_);
  aa_f_ = Eigen::VectorXd::Zero(aa_dim_);
  aa_g_prev_ = Eigen::VectorXd::Zero(aa_dim_);
  aa_f_prev_ = Eigen::VectorXd::Zero(aa_dim_);
  aa_dF_ = Eigen::MatrixXd::Zero(aa_dim_, mem);
  aa_dG_ = Eigen::MatrixXd::Zero(aa_dim_, mem);
  aa_gram_ = Eigen::MatrixXd::Zero(mem, mem);
  aa_chol_ = Eigen::MatrixXd::Zero(mem, mem);
  aa_gamma_ = Eigen::VectorXd::Zero(mem);
  x_start_ = Eigen::VectorXd::Zero(mem > 0 ? n : 0);
  z_start_ = Eigen::VectorXd::Zero(mem > 0 ? m : 0);
  y_start_ = Eigen::VectorXd::Zero(mem > 0 ? m : 0);
  anderson_reset();
}

void AdmmSolver::allocate_polish() {
  const int n = n_, m = mk_;
  polish_cached_ = false;
  if (!settings_.polish && !settings_.early_polish) return;
  polish_ldl_.analyze(K_.K);  // also the stage path's fallback (set_polish_rows)
  if (use_stage_) {
    polish_stage_.analyze(layout_, P_scaled_, A_scaled_);
    polish_diag_ = Eigen::VectorXd::Zero(n);
    polish_weight_ = Eigen::VectorXd::Zero(m);
  }
  set_polish_rows();
  polish_values_.assign(static_cast<std::size_t>(K_.K.nonZeros()), 0.0);
  active_.assign(static_cast<std::size_t>(m), 0);
  active_prev_.assign(static_cast<std::size_t>(m), 0);
  active_tried_.assign(static_cast<std::size_t>(m), 0);
  polish_rows_.assign(static_cast<std::size_t>(m), 0);
  pol_b_ = Eigen::VectorXd::Zero(m);
  pol_sol_ = Eigen::VectorXd::Zero(n + m);
  pol_res_ = Eigen::VectorXd::Zero(n + m);
  pol_xs_ = Eigen::VectorXd::Zero(n);
  pol_ys_ = Eigen::VectorXd::Zero(m);
  pol_Px_ = Eigen::VectorXd::Zero(n);
  pol_Aty_ = Eigen::VectorXd::Zero(n);
  pol_Ax_ = Eigen::VectorXd::Zero(m);
  pol_x_ = Eigen::VectorXd::Zero(n);
  pol_y_ = Eigen::VectorXd::Zero(m);
  pol_z_ = Eigen::VectorXd::Zero(m);
}

void AdmmSolver::set_rho_vector() {
  double* k_values = K_.values();
  for (int i = 0; i < mk_; ++i) {
    double r = rho_;
    if (row_type_[i] == RowType::free_row) r = kRhoMin;
    if (row_type_[i] == RowType::equality) r = kRhoEqualityFactor * rho_;
    rho_vec_[i] = r;
    rho_inv_[i] = 1.0 / r;
    k_values[K_.diag[n_ + i]] = -1.0 / r;
  }
}

void AdmmSolver::set_stage_rows() {
  if (!use_stage_) return;
  for (int i = 0; i < mk_; ++i) {
    row_class_[i] = row_type_[i] == RowType::inequality ? kClassInequality
                    : row_type_[i] == RowType::equality ? kClassEquality
                                                        : kClassFree;
  }
  stage_kkt_.set_rows(A_scaled_, row_class_.data());
}

void AdmmSolver::compute_scaling() {
  ruiz_equilibrate(qp_.P, Ak_, qp_.q, settings_.scaling_iterations, true, P_scaled_, A_scaled_, D_, E_, c_, col_norm_);
  D_inv_ = D_.cwiseInverse();
  E_inv_ = E_.cwiseInverse();
}

void AdmmSolver::scale_q() {
  q_scaled_ = c_ * D_.cwiseProduct(qp_.q);
  norm_q_ = inf_norm(qp_.q);
}

void AdmmSolver::scale_bounds() {
  for (int i = 0; i < mk_; ++i) {
    const double li = qp_.l[kept_[i]];
    const double ui = qp_.u[kept_[i]];
    lk_[i] = li;
    uk_[i] = ui;
    l_scaled_[i] = li <= -kInfinity ? -kInfinity : E_[i] * li;
    u_scaled_[i] = ui >= kInfinity ? kInfinity : E_[i] * ui;
  }
}

void AdmmSolver::fill_kkt_values() {
  double* k_values = K_.values();
  const double* p_val = P_scaled_.valuePtr();
  const double* a_val = A_scaled_.valuePtr();
  // Diagonal of K's P block starts from σ (a column of P may have no diagonal entry).
  for (int j = 0; j < n_; ++j) k_values[K_.diag[j]] = settings_.sigma;
  double max_p_diag = 1.0;
  for (std::size_t p = 0; p < K_.p_slot.size(); ++p) {
    if (K_.p_diagonal[p]) {
      k_values[K_.p_slot[p]] += p_val[p];
      max_p_diag = std::max(max_p_diag, std::abs(p_val[p]));
    } else {
      k_values[K_.p_slot[p]] = p_val[p];
    }
  }
  for (std::size_t p = 0; p < K_.a_slot.size(); ++p) k_values[K_.a_slot[p]] = a_val[p];
  convexity_floor_ = -kConvexityTolerance * max_p_diag;
}

void AdmmSolver::factor() {
  // P + σI must be positive (semi)definite up to rounding; the KKT matrix must then have
  // exactly n positive and mk negative pivots (quasi-definite).
  factor_ok_ = convex_ = false;
  if (!p_check_.factor(K_.values())) return;  // leading block: same value prefix as K
  for (double d : p_check_.d()) {
    if (d < convexity_floor_) return;
  }
  convex_ = true;
  if (use_stage_) {
    // H = P̄ + σI + Āᵀ R Ā is positive definite exactly when K is quasi-definite.
    factor_ok_ = stage_kkt_.factor(P_scaled_, settings_.sigma, class_weights(rho_, kRhoEqualityFactor * rho_, kRhoMin));
    return;
  }
  if (!kkt_.factor(K_.values())) return;
  factor_ok_ = kkt_.positive_pivots() == n_ && kkt_.negative_pivots() == mk_;
}

void AdmmSolver::update_q(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!accepts_data()) return;
  check_q_size(q);
  qp_.q = q;
  q_valid_ = all_qp_finite(qp_.q);
  scale_q();
  data_updated_ = true;
}

void AdmmSolver::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!accepts_data()) return;
  check_bounds_size(l, u);
  qp_.l = l;
  qp_.u = u;
  data_updated_ = true;
  bounds_valid_ = all_bounds_ok(qp_.l, qp_.u);
  if (!bounds_valid_) return;
  bool dropped_row_bounded = false;
  for (int i = 0; i < m_; ++i) {
    if (row_slot_[i] < 0 && classify(qp_.l[i], qp_.u[i]) != RowType::free_row) dropped_row_bounded = true;
  }
  if (dropped_row_bounded) {
    // A row dropped at setup is now constrained: new structure (allocates), cold start.
    build_structure();
    setup_status_ = factor_status();
    return;
  }
  scale_bounds();
  bool types_changed = false;
  for (int i = 0; i < mk_; ++i) {
    const RowType t = classify(lk_[i], uk_[i]);
    if (t != row_type_[i]) {
      row_type_[i] = t;
      types_changed = true;
    }
  }
  if (types_changed) {
    set_rho_vector();
    set_stage_rows();
    set_polish_rows();
    factor();
  }
}

bool AdmmSolver::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (!accepts_data()) return false;
  // New values in the original data, then a new equilibration and the KKT values from it.
  if (!take_matrix_values(P_upper, A, qp_)) return false;
  if (!matrices_valid_) return true;
  for (std::size_t p = 0; p < a_to_ak_.size(); ++p) {
    if (a_to_ak_[p] >= 0) Ak_.valuePtr()[a_to_ak_[p]] = qp_.A.valuePtr()[p];
  }
  compute_scaling();
  scale_q();
  scale_bounds();
  fill_kkt_values();
  set_stage_rows();
  set_polish_rows();
  // The previous solution, kept as a warm start, in the new scaled units.
  x_ = xu_.cwiseProduct(D_inv_);
  y_ = c_ * yu_.cwiseProduct(E_inv_);
  factor();
  setup_status_ = factor_status();
  return true;
}

}  // namespace mpc::detail::admm

namespace mpc {

std::vector<std::string> AdmmSettings::validate() const {
  detail::SettingsCheck c("admm");
  c.positive("rho", rho);
  c.positive("sigma", sigma);
  c.require(alpha > 0.0 && alpha < 2.0, "alpha", "must be in (0, 2)", alpha);
  c.non_negative("eps_abs", eps_abs);
  c.non_negative("eps_rel", eps_rel);
  if (eps_abs == 0.0 && eps_rel == 0.0) c.fail("eps_abs", "eps_abs and eps_rel must not both be 0");
  c.non_negative("eps_prim_inf", eps_prim_inf);
  c.non_negative("eps_dual_inf", eps_dual_inf);
  c.at_least("max_iter", max_iter, 1);
  c.at_least("check_interval", check_interval, 1);
  c.require(time_limit >= 0.0, "time_limit", "must be >= 0 (0 = none)", time_limit);
  c.at_least("scaling_iterations", scaling_iterations, 0);
  c.at_least("adaptive_rho_interval", adaptive_rho_interval, 1);
  c.require(adaptive_rho_tolerance > 1.0 && std::isfinite(adaptive_rho_tolerance), "adaptive_rho_tolerance",
            "must be > 1", adaptive_rho_tolerance);
  c.require(anderson_memory >= 0, "anderson_memory", "must be >= 0 (0 = off)", anderson_memory);
  c.require(early_polish_factor >= 1.0 && std::isfinite(early_polish_factor), "early_polish_factor", "must be >= 1",
            early_polish_factor);
  c.at_least("early_polish_max", early_polish_max, 0);
  c.positive("polish_delta", polish_delta);
  c.at_least("polish_refine_iter", polish_refine_iter, 0);
  c.at_least("stage_solver_min_block", stage_solver_min_block, 0);
  c.at_least("polish_corrections", polish_corrections, 0);
  return std::move(c).messages();
}

std::unique_ptr<QpSolver> make_admm_solver(const AdmmSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  return std::make_unique<detail::admm::AdmmSolver>(settings, nullptr);
}

std::unique_ptr<QpSolver> make_admm_solver(const MpcProblem& problem, const AdmmSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  return std::make_unique<detail::admm::AdmmSolver>(settings, &problem);
}

}  // namespace mpc
