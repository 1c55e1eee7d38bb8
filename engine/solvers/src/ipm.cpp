// Primal-dual interior-point QP solver with proximal regularization (the PIQP scheme of
// Schwan, Jiang, Kuhn, Jones 2023: an interior-point method applied to proximal-method-of-
// multipliers subproblems), for
//   minimize ½ xᵀ P x + qᵀ x  subject to  l ≤ A x ≤ u.
// Row i is an equality (l_i = u_i = b_i, free multiplier y_i), an inequality with a slack and a
// multiplier per finite side (s_u = u − A x ≥ 0 with z_u ≥ 0, s_l = A x − l ≥ 0 with z_l ≥ 0,
// y_i = z_u − z_l, so y > 0 on an active upper bound) or free (ignored, y_i = 0).
// With proximal centres ξ, λ, ν and weights ρ, δ > 0, each iteration is a Newton step on
//   F1 = P x + q + Aᵀ y + ρ (x − ξ)                   = 0
//   F2 = A_i x − b_i + δ (λ_i − y_i)                  = 0   (equality rows)
//   F3 = A_i x − u_i + s_u + δ (ν_u − z_u)            = 0   (upper sides)
//   F4 = l_i − A_i x + s_l + δ (ν_l − z_l)            = 0   (lower sides)
//   s ∘ z = σ μ                                            (every side)
// Eliminating ds and dz side by side (w = s/z + δ, W_i = (Σ_sides 1/w)⁻¹, W_i = δ on
// equalities) leaves the quasi-definite system
//   [P + ρI   Aᵀ] [dx]   [−F1]
//   [A       −W ] [dy] = [ r ],  r_i = −W_i (g_u/w_u − g_l/w_l),  g = F3|F4 − F5/z,
// factored once per iteration and solved twice (Mehrotra predictor, then corrector with
// σ = (μ_aff/μ)³), with iterative refinement against the same matrix. The side multipliers are
// recovered from the row solution dy (dz_u − dz_l = dy exactly), not from Ā dx, whose use would
// multiply the solve's row residual by 1/W ≈ 1/δ on active rows. Primal and dual
// variables take separate fraction-to-the-boundary steps. The centres move to the iterate
// when the primal (dual) residual fell by 5 %; ρ and δ shrink with μ to a floor. Diverging
// iterates away from unmoved centres are tested as infeasibility certificates.
// Polishing (settings.polish): when the iteration ends short of the tolerances (iteration or
// time limit) or stalls with μ at rounding level, the active set is guessed from the final
// iterate (side i active when z_i > s_i; equality rows always) and the equality-constrained QP on
// it is solved directly, as OSQP polishes:
//   [P̄ + δ_p I   Ā_actᵀ] [x̄]   [−q̄   ]
//   [Ā_act       −δ_p I ] [ȳ] = [ b̄_act],  inactive rows ȳ_i = 0 (a −1 pivot, their Ā entries zeroed),
// by iterative refinement against the unregularized matrix (δ_p = 0) started from the
// interior-point iterate (a proximal-point iteration, so dependent active rows of degenerate
// problems do no harm), and if that point fails the test, from zero; δ_p grows ×100 while the
// factorization fails. The polished point is
// kept only if it meets the termination test or lowers max(primal residual, dual residual,
// duality gap); it reuses the pattern of K and its symbolic analysis.
// The iterations run on the Ruiz-equilibrated problem (P̄ = c D P D, q̄ = c D q, Ā = E A D,
// [l̄, ū] = E [l, u]; x = D x̄, y = E ȳ / c); termination and results use the original units.
#include "ruiz.hpp"
#include "solver_base.hpp"
#include "sparse_kkt.hpp"
#include "mpc/solvers/ipm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mpc/common/error.hpp"
#include "mpc/linalg/ldl.hpp"

namespace mpc {

namespace {

/// A row with u − l ≤ this · max(1, |l|, |u|) is an equality.
constexpr double kEqualityTolerance = 1e-10;
/// −W on rows free on both sides: dy_i = 0 to working precision.
constexpr double kFreeRowWeight = 1e20;
/// P̄ + σI (σ = this · max(1, max P̄_jj)) must have n positive pivots for P to count as convex:
/// eigenvalues down to −σ pass (rounding in PSD data; Maros–Meszaros VALUES has λ_min ≈ −1e-6 λ_max).
constexpr double kConvexityShift = 1e-4;
/// Multipliers below this are lifted by it before a factorization (keeps s/z finite).
constexpr double kMultiplierFloor = 1e-15;
/// Proximal centres count as unmoved after this many rejected updates (infeasibility tests,
/// fine-tuned regularization floor).
constexpr int kStallCount = 5;
/// Refinement stops once ‖rhs − K d‖∞ ≤ this · (1 + ‖rhs‖∞).
constexpr double kRefinementTolerance = 1e-14;
/// Polishing: regularization δ_p of the reduced KKT matrix, refinement passes, and the stall
/// trigger (no 10 % fall of the termination measures over this many iterations with μ below
/// eps_abs) with its limit on attempts per solve.
constexpr double kPolishDelta = 1e-9;
constexpr double kPolishMaxDelta = 1e-5;
constexpr int kPolishRefinement = 25;
constexpr int kPolishStallIterations = 10;
constexpr int kPolishMaxAttempts = 3;

using detail::KktResiduals;
using detail::RowType;

/// s, z > 0 with s z = μ and z − s = c (the centred point nearest a signed slack/dual pair):
///   z = (c + √(c² + 4μ)) / 2, s = z − c, evaluated without cancellation.
void centre(double c, double mu, double& s, double& z) {
  const double r = std::sqrt(c * c + 4.0 * mu);
  if (c >= 0.0) {
    z = 0.5 * (c + r);
    s = 2.0 * mu / (c + r);
  } else {
    s = 0.5 * (r - c);
    z = 2.0 * mu / (r - c);
  }
}

class IpmSolver final : public detail::SolverBase {
 public:
  explicit IpmSolver(const IpmSettings& settings) : SolverBase(IpmInfo{}, settings.max_iter + 1), settings_(settings) {}

  const char* name() const override { return "ipm"; }
  SolveStatus setup(const Qp& qp) override;
  void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) override;
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                     const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  const QpResult& solve() override;

 private:
  /// Row types and finite sides from qp_.l, qp_.u; false if a bound is invalid.
  bool classify_rows();
  void compute_scaling();
  void scale_q();
  void scale_bounds();
  /// Off-diagonal P̄ and Ā values into K, P̄_jj into pdiag_.
  void fill_matrix_values();
  /// Cholesky-type check of P̄ + σI on the leading block of K. Sets convex_.
  void check_convexity();
  /// Diagonal of K from ρ, δ and the current s, z (w_u, w_l, W). No allocation.
  void set_kkt_diagonal();
  /// LDLᵀ of K with the quasi-definite inertia (n positive, m negative pivots).
  bool factor_kkt();
  /// sol_ = K⁻¹ rhs_ with iterative refinement. No allocation.
  void solve_kkt();
  /// Ā x̄, P̄ x̄, Āᵀ ȳ, the dual residual rd = P̄ x̄ + q̄ + Āᵀ ȳ and the (original-unit) norms of
  /// the unregularized primal and dual residuals that drive the proximal updates.
  void compute_scaled_residuals();
  /// Regularized residuals F1..F4 at the current iterate.
  void compute_regularized_residuals();
  /// Newton direction for complementarity targets s∘z + corr − target (corr from the
  /// predictor when `corrector`). No allocation.
  void newton_direction(double target, bool corrector);
  /// Largest steps in (0, 1] keeping s ≥ 0 (primal) and z ≥ 0 (dual).
  void max_steps(double& alpha_p, double& alpha_d) const;
  double complementarity() const;
  /// Original-unit x, y, residuals and gap; true if the termination test passes.
  bool evaluate_termination();
  void initial_point_cold();
  void initial_point_warm(bool explicit_start);
  bool primal_infeasible();
  bool dual_infeasible();
  /// max(primal residual, dual residual, duality gap) of the last evaluate_termination().
  double termination_measure() const { return std::max({res_.primal, res_.dual, gap_}); }
  /// The polishing step of the file comment on the current iterate. Returns true if the
  /// polished point was taken (x_, y_ replaced): when it passes the termination test, or, unless
  /// `require_pass`, when it lowers termination_measure(). The factorization of K is
  /// overwritten either way. No allocation.
  bool polish(bool require_pass);
  /// The iteration record of the last evaluate_termination() after steps α_p, α_d (when recording).
  void record_iteration(int iteration, double alpha_p, double alpha_d);
  void finish(SolveStatus status, int iterations);

  IpmSettings settings_;
  IpmInfo& info_ipm_ = std::get<IpmInfo>(info_);
  Qp qp_;

  // KKT matrix K = [P̄ + ρI, Āᵀ; Ā, −W], (n + m) x (n + m); its diagonal from pdiag_, ρ and W.
  detail::KktMatrix K_;
  Eigen::VectorXd pdiag_;         ///< n, P̄_jj
  SparseLdl kkt_;
  SparseLdl p_check_;
  bool convex_ = false;

  // Equilibration.
  SparseMatrix P_scaled_, A_scaled_;
  Eigen::VectorXd q_s_, l_s_, u_s_, b_s_;  ///< n, m, m, m (b̄ on equality rows)
  Eigen::VectorXd D_, E_;
  double c_ = 1.0;
  Eigen::VectorXd col_norm_;

  // Rows.
  std::vector<RowType> row_type_;  ///< m
  std::vector<char> has_l_, has_u_;  ///< m, finite lower / upper side of an inequality row
  int n_sides_ = 0;

  // Iterates (scaled) and proximal centres.
  Eigen::VectorXd x_, y_, zl_, zu_, sl_, su_;  ///< n, m, m, m, m, m
  Eigen::VectorXd xi_, lam_, nul_, nuu_;      ///< n, m, m, m
  double rho_ = 0.0, delta_ = 0.0, mu_ = 0.0, reg_floor_ = 0.0;
  int no_primal_update_ = 0, no_dual_update_ = 0;

  // Directions and workspace.
  Eigen::VectorXd dx_, dy_, dzl_, dzu_, dsl_, dsu_;  ///< n, m, m, m, m, m
  Eigen::VectorXd corr_l_, corr_u_;  ///< m: predictor ds∘dz per side
  Eigen::VectorXd wl_, wu_, W_;      ///< m
  Eigen::VectorXd F1_, F2_, F3_, F4_;  ///< n, m, m, m
  Eigen::VectorXd gl_, gu_;           ///< m
  Eigen::VectorXd rhs_, sol_, kres_, kd_;  ///< n + m
  Eigen::VectorXd Ax_, Px_, Aty_, rd_;  ///< m, n, n, n (scaled)
  double prim_nr_ = 0.0, dual_nr_ = 0.0;

  // Original units.
  Eigen::VectorXd xu_, yu_, Axu_, Pxu_, Atyu_;  ///< n, m, m, n, n
  Eigen::VectorXd cert_y_, cert_x_, cert_Ax_, cert_Px_, cert_Aty_;  ///< m, n, m, n, n
  KktResiduals res_;   ///< of the last evaluate_termination()
  double gap_ = 0.0;   ///< its duality gap

  // Polishing workspace (pattern of K).
  SparseMatrix K_polish_;            ///< reduced KKT matrix without δ_p, for refinement
  std::vector<double> polish_values_;  ///< nnz(K): the factored values (with δ_p)
  Eigen::VectorXd polish_rhs_, polish_sol_, polish_best_;  ///< n + m
  Eigen::VectorXd keep_x_, keep_y_;          ///< n, m: the iterate before polishing
};

// ---------------------------------------------------------------------------------------------
// Setup and updates.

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
  x_ = zn(); xi_ = zn(); dx_ = zn(); F1_ = zn(); Px_ = zn(); Aty_ = zn(); rd_ = zn();
  y_ = zm(); zl_ = zm(); zu_ = zm(); sl_ = zm(); su_ = zm();
  lam_ = zm(); nul_ = zm(); nuu_ = zm();
  dy_ = zm(); dzl_ = zm(); dzu_ = zm(); dsl_ = zm(); dsu_ = zm(); corr_l_ = zm(); corr_u_ = zm();
  wl_ = zm(); wu_ = zm(); W_ = zm(); F2_ = zm(); F3_ = zm(); F4_ = zm(); gl_ = zm(); gu_ = zm();
  Ax_ = zm();
  rhs_ = Eigen::VectorXd::Zero(nk);
  sol_ = Eigen::VectorXd::Zero(nk);
  kres_ = Eigen::VectorXd::Zero(nk);
  kd_ = Eigen::VectorXd::Zero(nk);
  xu_ = zn(); Pxu_ = zn(); Atyu_ = zn(); yu_ = zm(); Axu_ = zm();
  cert_y_ = zm(); cert_x_ = zn(); cert_Ax_ = zm(); cert_Px_ = zn(); cert_Aty_ = zn();

  check_convexity();
  return end_setup(convex_ ? SolveStatus::unsolved : SolveStatus::non_convex);
}

bool IpmSolver::classify_rows() {
  bool valid = true;
  n_sides_ = 0;
  for (int i = 0; i < m_; ++i) {
    const double li = qp_.l[i];
    const double ui = qp_.u[i];
    if (std::isnan(li) || std::isnan(ui) || li > ui || li >= kInfinity || ui <= -kInfinity) {
      valid = false;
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
  return valid;
}

void IpmSolver::compute_scaling() {
  detail::ruiz_equilibrate(qp_.P, qp_.A, qp_.q, settings_.scaling_iterations, settings_.scale_cost, P_scaled_, A_scaled_,
                           D_, E_, c_, col_norm_);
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
  q_valid_ = detail::all_finite(qp_.q);
  scale_q();
}

void IpmSolver::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!accepts_data()) return;
  check_bounds_size(l, u);
  qp_.l = l;
  qp_.u = u;
  bounds_valid_ = classify_rows();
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

// ---------------------------------------------------------------------------------------------
// Linear algebra.

void IpmSolver::set_kkt_diagonal() {
  double* k_values = K_.values();
  for (int j = 0; j < n_; ++j) k_values[K_.diag[j]] = pdiag_[j] + rho_;
  for (int i = 0; i < m_; ++i) {
    double w;
    switch (row_type_[i]) {
      case RowType::free_row: w = kFreeRowWeight; break;
      case RowType::equality: w = delta_; break;
      default: {
        // W = (Σ 1/w_side)⁻¹ with w_side = s/z + δ.
        double theta = 0.0;
        if (has_u_[i]) {
          wu_[i] = su_[i] / zu_[i] + delta_;
          theta += 1.0 / wu_[i];
        }
        if (has_l_[i]) {
          wl_[i] = sl_[i] / zl_[i] + delta_;
          theta += 1.0 / wl_[i];
        }
        w = 1.0 / theta;
      }
    }
    W_[i] = w;
    k_values[K_.diag[n_ + i]] = -w;
  }
}

bool IpmSolver::factor_kkt() {
  if (!kkt_.factor(K_.values())) return false;
  return kkt_.positive_pivots() == n_ && kkt_.negative_pivots() == m_;
}

void IpmSolver::solve_kkt() {
  sol_ = rhs_;
  kkt_.solve_in_place(sol_);
  if (settings_.max_refinement <= 0) return;
  const double tol = kRefinementTolerance * (1.0 + rhs_.lpNorm<Eigen::Infinity>());
  double prev = std::numeric_limits<double>::infinity();
  for (int k = 0; k < settings_.max_refinement; ++k) {
    symmetric_upper_multiply(K_.K, sol_, kd_);
    kres_.noalias() = rhs_ - kd_;
    const double r = kres_.lpNorm<Eigen::Infinity>();
    if (!(r > tol) || !(r < 0.5 * prev)) break;
    prev = r;
    kkt_.solve_in_place(kres_);
    sol_ += kres_;
  }
}

// ---------------------------------------------------------------------------------------------
// Residuals.

void IpmSolver::compute_scaled_residuals() {
  const int* a_outer = A_scaled_.outerIndexPtr();
  const int* a_inner = A_scaled_.innerIndexPtr();
  const double* a_val = A_scaled_.valuePtr();
  Ax_.setZero();
  for (int j = 0; j < n_; ++j) {
    const double xj = x_[j];
    double s = 0.0;
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
      Ax_[a_inner[p]] += a_val[p] * xj;
      s += a_val[p] * y_[a_inner[p]];
    }
    Aty_[j] = s;
  }
  symmetric_upper_multiply(P_scaled_, x_, Px_);
  dual_nr_ = 0.0;
  for (int j = 0; j < n_; ++j) {
    rd_[j] = Px_[j] + q_s_[j] + Aty_[j];
    dual_nr_ = std::max(dual_nr_, std::abs(rd_[j] / D_[j]));
  }
  dual_nr_ /= c_;
  prim_nr_ = 0.0;
  for (int i = 0; i < m_; ++i) {
    double r = 0.0;
    if (row_type_[i] == RowType::equality) {
      r = std::abs(Ax_[i] - b_s_[i]);
    } else if (row_type_[i] == RowType::inequality) {
      if (has_u_[i]) r = std::max(r, std::abs(Ax_[i] - u_s_[i] + su_[i]));
      if (has_l_[i]) r = std::max(r, std::abs(l_s_[i] - Ax_[i] + sl_[i]));
    }
    prim_nr_ = std::max(prim_nr_, r / E_[i]);
  }
}

void IpmSolver::compute_regularized_residuals() {
  for (int j = 0; j < n_; ++j) F1_[j] = rd_[j] + rho_ * (x_[j] - xi_[j]);
  for (int i = 0; i < m_; ++i) {
    F2_[i] = F3_[i] = F4_[i] = 0.0;
    if (row_type_[i] == RowType::equality) {
      F2_[i] = Ax_[i] - b_s_[i] + delta_ * (lam_[i] - y_[i]);
    } else if (row_type_[i] == RowType::inequality) {
      if (has_u_[i]) F3_[i] = Ax_[i] - u_s_[i] + su_[i] + delta_ * (nuu_[i] - zu_[i]);
      if (has_l_[i]) F4_[i] = l_s_[i] - Ax_[i] + sl_[i] + delta_ * (nul_[i] - zl_[i]);
    }
  }
}

void IpmSolver::newton_direction(double target, bool corrector) {
  const int n = n_;
  for (int j = 0; j < n; ++j) rhs_[j] = -F1_[j];
  for (int i = 0; i < m_; ++i) {
    double r = 0.0;
    if (row_type_[i] == RowType::equality) {
      r = -F2_[i];
    } else if (row_type_[i] == RowType::inequality) {
      // g = F3|F4 − F5/z with F5 = s z + corr − target; r = −W (g_u/w_u − g_l/w_l).
      double t = 0.0;
      if (has_u_[i]) {
        const double f5 = su_[i] * zu_[i] + (corrector ? corr_u_[i] : 0.0) - target;
        gu_[i] = F3_[i] - f5 / zu_[i];
        t += gu_[i] / wu_[i];
      }
      if (has_l_[i]) {
        const double f5 = sl_[i] * zl_[i] + (corrector ? corr_l_[i] : 0.0) - target;
        gl_[i] = F4_[i] - f5 / zl_[i];
        t -= gl_[i] / wl_[i];
      }
      r = -W_[i] * t;
    }
    rhs_[n + i] = r;
  }
  solve_kkt();
  dx_ = sol_.head(n);
  // Side variables from the row solution dy. Recovering dz from Ā dx would amplify the solve's
  // row residual by 1/W (up to 1/δ on active rows) into the dual residual; instead dz_u − dz_l = dy
  // exactly, and the residual lands, unscaled, in the primal side equations. One side: dz = ±dy.
  // Two sides: with t = r + W dy (the Ā dx that row i of the solve implies), the less active side
  // (larger w) takes dz = (±t + g)/w and the other side the difference.
  for (int i = 0; i < m_; ++i) {
    dzu_[i] = dzl_[i] = dsu_[i] = dsl_[i] = 0.0;
    if (row_type_[i] == RowType::free_row) {
      dy_[i] = 0.0;
      continue;
    }
    dy_[i] = sol_[n + i];
    if (row_type_[i] == RowType::equality) continue;
    if (has_u_[i] && has_l_[i]) {
      const double t = rhs_[n + i] + W_[i] * dy_[i];
      if (wu_[i] <= wl_[i]) {
        dzl_[i] = (gl_[i] - t) / wl_[i];
        dzu_[i] = dy_[i] + dzl_[i];
      } else {
        dzu_[i] = (t + gu_[i]) / wu_[i];
        dzl_[i] = dzu_[i] - dy_[i];
      }
    } else if (has_u_[i]) {
      dzu_[i] = dy_[i];
    } else {
      dzl_[i] = -dy_[i];
    }
    if (has_u_[i]) {
      const double f5 = su_[i] * zu_[i] + (corrector ? corr_u_[i] : 0.0) - target;
      dsu_[i] = (-f5 - su_[i] * dzu_[i]) / zu_[i];
    }
    if (has_l_[i]) {
      const double f5 = sl_[i] * zl_[i] + (corrector ? corr_l_[i] : 0.0) - target;
      dsl_[i] = (-f5 - sl_[i] * dzl_[i]) / zl_[i];
    }
  }
}

void IpmSolver::max_steps(double& alpha_p, double& alpha_d) const {
  alpha_p = 1.0;
  alpha_d = 1.0;
  for (int i = 0; i < m_; ++i) {
    if (has_u_[i]) {
      if (dsu_[i] < 0.0) alpha_p = std::min(alpha_p, -su_[i] / dsu_[i]);
      if (dzu_[i] < 0.0) alpha_d = std::min(alpha_d, -zu_[i] / dzu_[i]);
    }
    if (has_l_[i]) {
      if (dsl_[i] < 0.0) alpha_p = std::min(alpha_p, -sl_[i] / dsl_[i]);
      if (dzl_[i] < 0.0) alpha_d = std::min(alpha_d, -zl_[i] / dzl_[i]);
    }
  }
}

double IpmSolver::complementarity() const {
  if (n_sides_ == 0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < m_; ++i) {
    if (has_u_[i]) sum += su_[i] * zu_[i];
    if (has_l_[i]) sum += sl_[i] * zl_[i];
  }
  return sum / n_sides_;
}

bool IpmSolver::evaluate_termination() {
  // Original units: x = D x̄, y = E ȳ / c; A x, P x, Aᵀ y on the original data.
  for (int j = 0; j < n_; ++j) xu_[j] = D_[j] * x_[j];
  for (int i = 0; i < m_; ++i) yu_[i] = row_type_[i] == RowType::free_row ? 0.0 : E_[i] * y_[i] / c_;
  const int* a_outer = qp_.A.outerIndexPtr();
  const int* a_inner = qp_.A.innerIndexPtr();
  const double* a_val = qp_.A.valuePtr();
  Axu_.setZero();
  for (int j = 0; j < n_; ++j) {
    const double xj = xu_[j];
    double s = 0.0;
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
      Axu_[a_inner[p]] += a_val[p] * xj;
      s += a_val[p] * yu_[a_inner[p]];
    }
    Atyu_[j] = s;
  }
  symmetric_upper_multiply(qp_.P, xu_, Pxu_);
  double bound_term = 0.0;
  res_ = KktResiduals{};
  for (int i = 0; i < m_; ++i) {
    const double ax = Axu_[i];
    const double zi = std::clamp(ax, qp_.l[i], qp_.u[i]);
    res_.primal = std::max(res_.primal, std::abs(ax - zi));
    res_.norm_Ax = std::max(res_.norm_Ax, std::abs(ax));
    res_.norm_z = std::max(res_.norm_z, std::abs(zi));
    const double yi = yu_[i];
    if (yi > 0.0 && qp_.u[i] < kInfinity) bound_term += qp_.u[i] * yi;
    if (yi < 0.0 && qp_.l[i] > -kInfinity) bound_term += qp_.l[i] * yi;
  }
  for (int j = 0; j < n_; ++j) {
    res_.dual = std::max(res_.dual, std::abs(Pxu_[j] + qp_.q[j] + Atyu_[j]));
    res_.norm_Px = std::max(res_.norm_Px, std::abs(Pxu_[j]));
    res_.norm_Aty = std::max(res_.norm_Aty, std::abs(Atyu_[j]));
    res_.norm_q = std::max(res_.norm_q, std::abs(qp_.q[j]));
  }
  const double xPx = xu_.dot(Pxu_);
  const double qx = qp_.q.dot(xu_);
  gap_ = std::abs(xPx + qx + bound_term);
  const double ea = settings_.eps_abs;
  const double er = settings_.eps_rel;
  const bool gap_ok = !settings_.check_duality_gap ||
                      gap_ <= ea + er * std::max({std::abs(xPx), std::abs(qx), std::abs(bound_term)});
  return res_.within(ea, er) && gap_ok && std::isfinite(gap_);
}

// ---------------------------------------------------------------------------------------------
// Starting points.

void IpmSolver::initial_point_cold() {
  // Regularized least squares with s = z = 1 in the barrier weights (w = 1 + δ per side):
  //   [P̄ + ρI  Āᵀ; Ā  −W] [x; y] = [−q̄; r],  r_i = b̄_i (equality), W_i (ū_i/w_u + l̄_i/w_l)
  // then z_u = (Ā x − ū)/w_u, z_l = (l̄ − Ā x)/w_l, s = −z, shifted into the positive orthant
  // and centred (s z = μ per side, z − s preserved).
  for (int i = 0; i < m_; ++i) {
    su_[i] = zu_[i] = has_u_[i] ? 1.0 : 0.0;
    sl_[i] = zl_[i] = has_l_[i] ? 1.0 : 0.0;
  }
  set_kkt_diagonal();
  int retries = 0;
  while (!factor_kkt() && retries < settings_.max_factor_retries) {
    ++info_ipm_.factor_retries;
    rho_ *= 100.0;
    delta_ *= 100.0;
    ++retries;
    set_kkt_diagonal();
  }
  for (int j = 0; j < n_; ++j) rhs_[j] = -q_s_[j];
  for (int i = 0; i < m_; ++i) {
    double r = 0.0;
    if (row_type_[i] == RowType::equality) {
      r = b_s_[i];
    } else if (row_type_[i] == RowType::inequality) {
      double t = 0.0;
      if (has_u_[i]) t += u_s_[i] / wu_[i];
      if (has_l_[i]) t += l_s_[i] / wl_[i];
      r = W_[i] * t;
    }
    rhs_[n_ + i] = r;
  }
  solve_kkt();
  x_ = sol_.head(n_);
  const int* a_outer = A_scaled_.outerIndexPtr();
  const int* a_inner = A_scaled_.innerIndexPtr();
  const double* a_val = A_scaled_.valuePtr();
  Ax_.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) Ax_[a_inner[p]] += a_val[p] * x_[j];
  }
  double shift_s = 0.0, shift_z = 0.0;
  for (int i = 0; i < m_; ++i) {
    y_[i] = row_type_[i] == RowType::equality ? sol_[n_ + i] : 0.0;
    if (has_u_[i]) {
      zu_[i] = (Ax_[i] - u_s_[i]) / wu_[i];
      su_[i] = -zu_[i];
      shift_s = std::max(shift_s, -su_[i]);
      shift_z = std::max(shift_z, -zu_[i]);
    }
    if (has_l_[i]) {
      zl_[i] = (l_s_[i] - Ax_[i]) / wl_[i];
      sl_[i] = -zl_[i];
      shift_s = std::max(shift_s, -sl_[i]);
      shift_z = std::max(shift_z, -zl_[i]);
    }
  }
  if (n_sides_ > 0) {
    for (int i = 0; i < m_; ++i) {
      if (has_u_[i]) {
        su_[i] += shift_s;
        zu_[i] += shift_z;
      }
      if (has_l_[i]) {
        sl_[i] += shift_s;
        zl_[i] += shift_z;
      }
    }
    const double mu0 = std::max(complementarity(), 1e-10);
    for (int i = 0; i < m_; ++i) {
      if (has_u_[i]) centre(zu_[i] - shift_z, mu0, su_[i], zu_[i]);
      if (has_l_[i]) centre(zl_[i] - shift_z, mu0, sl_[i], zl_[i]);
    }
  }
  for (int i = 0; i < m_; ++i) {
    if (row_type_[i] == RowType::inequality) y_[i] = zu_[i] - zl_[i];
  }
}

void IpmSolver::initial_point_warm(bool explicit_start) {
  // x, y from the previous solution (or the given pair); per side the signed slack σ and the
  // multiplier estimate ζ = max(±y, 0) are centred to s z = μ_w with z − s = ζ − σ.
  if (explicit_start) {
    for (int j = 0; j < n_; ++j) x_[j] = warm_x_[j] / D_[j];
    for (int i = 0; i < m_; ++i) y_[i] = c_ * warm_y_[i] / E_[i];
  }
  const int* a_outer = A_scaled_.outerIndexPtr();
  const int* a_inner = A_scaled_.innerIndexPtr();
  const double* a_val = A_scaled_.valuePtr();
  Ax_.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) Ax_[a_inner[p]] += a_val[p] * x_[j];
  }
  const double mu_w = settings_.warm_start_mu;
  for (int i = 0; i < m_; ++i) {
    zu_[i] = zl_[i] = su_[i] = sl_[i] = 0.0;
    if (row_type_[i] == RowType::free_row) y_[i] = 0.0;
    if (row_type_[i] != RowType::inequality) continue;
    if (has_u_[i]) centre(std::max(y_[i], 0.0) - (u_s_[i] - Ax_[i]), mu_w, su_[i], zu_[i]);
    if (has_l_[i]) centre(std::max(-y_[i], 0.0) - (Ax_[i] - l_s_[i]), mu_w, sl_[i], zl_[i]);
    y_[i] = zu_[i] - zl_[i];
  }
}

// ---------------------------------------------------------------------------------------------
// Infeasibility.

bool IpmSolver::primal_infeasible() {
  if (m_ == 0) return false;
  // δy = y − λ (equality rows), (z_u − ν_u) − (z_l − ν_l) (inequality rows), in original units,
  // projected on the polar of the recession cone of [l, u].
  double norm = 0.0, support = 0.0;
  for (int i = 0; i < m_; ++i) {
    double d = 0.0;
    if (row_type_[i] == RowType::equality) d = y_[i] - lam_[i];
    if (row_type_[i] == RowType::inequality) d = (zu_[i] - nuu_[i]) - (zl_[i] - nul_[i]);
    d *= E_[i] / c_;
    if (qp_.u[i] >= kInfinity) d = std::min(d, 0.0);
    if (qp_.l[i] <= -kInfinity) d = std::max(d, 0.0);
    cert_y_[i] = d;
    norm = std::max(norm, std::abs(d));
    if (d > 0.0) support += qp_.u[i] * d;
    if (d < 0.0) support += qp_.l[i] * d;
  }
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  return detail::farkas_test(qp_.A, cert_y_, support, settings_.eps_prim_inf * norm, cert_Aty_);
}

bool IpmSolver::dual_infeasible() {
  // δx = x − ξ in original units: P δx ≈ 0, qᵀ δx < 0, A δx in the recession cone of [l, u].
  double norm = 0.0, qdx = 0.0;
  for (int j = 0; j < n_; ++j) {
    cert_x_[j] = D_[j] * (x_[j] - xi_[j]);
    norm = std::max(norm, std::abs(cert_x_[j]));
    qdx += qp_.q[j] * cert_x_[j];
  }
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  return detail::unbounded_ray_test(qp_.P, qp_.A, qp_.l, qp_.u, cert_x_, qdx, settings_.eps_dual_inf * norm, cert_Px_,
                                    cert_Ax_);
}

// ---------------------------------------------------------------------------------------------
// Polishing.

bool IpmSolver::polish(bool require_pass) {
  evaluate_termination();
  const double before = termination_measure();
  const int n = n_, m = m_;
  // Unregularized reduced matrix in K_polish_, factored values (with δ_p) in polish_values_.
  double* kp = K_polish_.valuePtr();
  std::copy(K_.values(), K_.values() + K_.K.nonZeros(), kp);
  for (int j = 0; j < n; ++j) {
    kp[K_.diag[j]] = pdiag_[j];
    polish_rhs_[j] = -q_s_[j];
  }
  for (int i = 0; i < m; ++i) {
    // +1: upper side (or equality) active, −1: lower side active, 0: inactive.
    int side = 0;
    if (row_type_[i] == RowType::equality) {
      side = 1;
      polish_rhs_[n + i] = b_s_[i];
    } else if (row_type_[i] == RowType::inequality) {
      const bool up = has_u_[i] && zu_[i] > su_[i];
      const bool lo = has_l_[i] && zl_[i] > sl_[i];
      if (up && (!lo || zu_[i] >= zl_[i])) {
        side = 1;
        polish_rhs_[n + i] = u_s_[i];
      } else if (lo) {
        side = -1;
        polish_rhs_[n + i] = l_s_[i];
      }
    }
    if (side == 0) polish_rhs_[n + i] = 0.0;
    kp[K_.diag[n + i]] = side != 0 ? 0.0 : -1.0;
    kd_[i] = side != 0 ? 1.0 : 0.0;  // scratch: row i active
  }
  const int* a_inner = A_scaled_.innerIndexPtr();
  for (std::size_t p = 0; p < K_.a_slot.size(); ++p) {
    if (kd_[a_inner[p]] == 0.0) kp[K_.a_slot[p]] = 0.0;
  }
  // Factor with δ_p, raised ×100 while the factorization fails (its pivots can lose the
  // quasi-definite signs to rounding when δ_p is far below the entries of Ā).
  bool factored = false;
  for (double delta = kPolishDelta; !factored && delta <= kPolishMaxDelta; delta *= 100.0) {
    std::copy(kp, kp + K_polish_.nonZeros(), polish_values_.begin());
    for (int j = 0; j < n; ++j) polish_values_[K_.diag[j]] += delta;
    for (int i = 0; i < m; ++i) {
      if (kp[K_.diag[n + i]] == 0.0) polish_values_[K_.diag[n + i]] = -delta;
    }
    factored = kkt_.factor(polish_values_.data()) && kkt_.positive_pivots() == n && kkt_.negative_pivots() == m;
  }
  if (!factored) return false;
  // Refinement d ← d + K_δ⁻¹ (rhs − K₀ d), the proximal point iteration on the reduced system:
  // first from the current iterate (it converges also when the active rows are dependent, to
  // the solution nearest the iterate), then, if that point fails the termination test, from
  // d = 0 (the plain regularized solve, better when the iterate is far off).
  keep_x_ = x_;
  keep_y_ = y_;
  double best = before;
  bool have_best = false;
  for (int start = 0; start < 2; ++start) {
    if (start == 0) {
      polish_sol_.head(n) = keep_x_;
      for (int i = 0; i < m; ++i) polish_sol_[n + i] = kp[K_.diag[n + i]] == 0.0 ? keep_y_[i] : 0.0;
    } else {
      polish_sol_.setZero();
    }
    double prev = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kPolishRefinement; ++k) {
      symmetric_upper_multiply(K_polish_, polish_sol_, kd_);
      kres_.noalias() = polish_rhs_ - kd_;
      const double r = kres_.lpNorm<Eigen::Infinity>();
      if (!(r < 0.9 * prev)) break;
      prev = r;
      kkt_.solve_in_place(kres_);
      polish_sol_ += kres_;
    }
    if (!detail::all_finite(polish_sol_)) continue;
    x_ = polish_sol_.head(n);
    y_ = polish_sol_.tail(m);
    if (evaluate_termination()) return true;
    if (termination_measure() < best) {
      best = termination_measure();
      polish_best_ = polish_sol_;
      have_best = true;
    }
  }
  if (have_best && !require_pass) {
    x_ = polish_best_.head(n);
    y_ = polish_best_.tail(m);
  } else {
    x_ = keep_x_;
    y_ = keep_y_;
  }
  evaluate_termination();
  return have_best && !require_pass;
}

// Solve.

void IpmSolver::record_iteration(int iteration, double alpha_p, double alpha_d) {
  IterationRecord r;
  r.iteration = iteration;
  r.primal_residual = res_.primal;
  r.dual_residual = res_.dual;
  r.gap = gap_;
  r.mu = mu_;
  r.rho = rho_;
  r.step = alpha_p;
  r.dual_step = alpha_d;
  record(r);
}

void IpmSolver::finish(SolveStatus status, int iterations) {
  evaluate_termination();  // x, y, residuals of the returned iterate in the original units
  result_.x = xu_;
  result_.y = yu_;
  result_.objective = qp_.objective(xu_);
  result_.primal_residual = res_.primal;
  result_.dual_residual = res_.dual;
  clear_certificates();
  if (status == SolveStatus::primal_infeasible) {
    result_.primal_infeasibility_certificate = cert_y_ / cert_y_.lpNorm<Eigen::Infinity>();
  }
  if (status == SolveStatus::dual_infeasible) {
    result_.dual_infeasibility_certificate = cert_x_ / cert_x_.lpNorm<Eigen::Infinity>();
  }
  info_ipm_.mu = mu_;
  info_ipm_.rho = rho_;
  info_ipm_.delta = delta_;
  end_solve(status, iterations);
}

const QpResult& IpmSolver::solve() {
  info_ipm_ = IpmInfo{};
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);

  rho_ = settings_.rho_init;
  delta_ = settings_.delta_init;
  reg_floor_ = settings_.reg_limit;
  no_primal_update_ = no_dual_update_ = 0;
  if (warm_pending_) {
    initial_point_warm(true);
    warm_pending_ = false;
  } else if (settings_.warm_start && have_solution_) {
    initial_point_warm(false);
  } else {
    initial_point_cold();
  }
  xi_ = x_;
  lam_ = y_;
  nul_ = zl_;
  nuu_ = zu_;
  mu_ = complementarity();
  compute_scaled_residuals();
  double prev_prim = prim_nr_;
  double prev_dual = dual_nr_;

  const double tau = settings_.step_fraction;
  SolveStatus status = SolveStatus::unsolved;
  int iter = 0;
  double best_measure = std::numeric_limits<double>::infinity();
  int best_iter = 0, polish_attempts = 0;
  double alpha_p = IterationRecord::kNone, alpha_d = IterationRecord::kNone;  // of the last step
  for (;;) {
    const bool terminated = evaluate_termination();
    if (recording()) record_iteration(iter, alpha_p, alpha_d);
    if (terminated) {
      status = SolveStatus::solved;
      break;
    }
    if (termination_measure() < 0.9 * best_measure) {
      best_measure = termination_measure();
      best_iter = iter;
    }
    // Stalled at rounding level: polishing may finish what the iteration cannot.
    if (settings_.polish && polish_attempts < kPolishMaxAttempts && mu_ < settings_.eps_abs &&
        iter - best_iter >= kPolishStallIterations) {
      ++polish_attempts;
      ++info_ipm_.polish_attempts;
      best_iter = iter;
      if (polish(true)) {
        info_ipm_.polished = true;
        mark("polished");
        status = SolveStatus::solved;
        break;
      }
      mark("polish");
    }
    if (no_dual_update_ > kStallCount && primal_infeasible()) {
      status = SolveStatus::primal_infeasible;
      break;
    }
    if (no_primal_update_ > kStallCount && dual_infeasible()) {
      status = SolveStatus::dual_infeasible;
      break;
    }
    if (iter >= settings_.max_iter || time_limit_reached(settings_.time_limit)) {
      status = iter >= settings_.max_iter ? SolveStatus::max_iterations : SolveStatus::time_limit;
      if (settings_.polish) {
        ++info_ipm_.polish_attempts;
        info_ipm_.polished = polish(false);
        if (info_ipm_.polished && evaluate_termination()) status = SolveStatus::solved;
        mark(info_ipm_.polished ? "polished" : "polish");
      }
      break;
    }
    ++iter;

    // Keep multipliers off zero; let ρ, δ go below the floor once when progress stalls there.
    for (int i = 0; i < m_; ++i) {
      if (has_u_[i] && zu_[i] < kMultiplierFloor) zu_[i] += kMultiplierFloor;
      if (has_l_[i] && zl_[i] < kMultiplierFloor) zl_[i] += kMultiplierFloor;
    }
    if (reg_floor_ > settings_.reg_finetune_limit &&
        ((no_primal_update_ > kStallCount && rho_ <= reg_floor_) || (no_dual_update_ > kStallCount && delta_ <= reg_floor_))) {
      reg_floor_ = settings_.reg_finetune_limit;
    }

    set_kkt_diagonal();
    bool factored = factor_kkt();
    for (int retry = 0; !factored && retry < settings_.max_factor_retries; ++retry) {
      ++info_ipm_.factor_retries;
      rho_ *= 100.0;
      delta_ *= 100.0;
      reg_floor_ = std::min(10.0 * reg_floor_, settings_.eps_abs > 0.0 ? settings_.eps_abs : 1e-8);
      set_kkt_diagonal();
      factored = factor_kkt();
    }
    if (!factored) {
      status = SolveStatus::unsolved;
      break;
    }
    compute_regularized_residuals();

    alpha_p = 1.0;
    alpha_d = 1.0;
    if (n_sides_ > 0) {
      // Predictor (affine scaling, target 0), then σ = (μ_aff / μ)³ and the corrector.
      newton_direction(0.0, false);
      max_steps(alpha_p, alpha_d);
      alpha_p *= tau;
      alpha_d *= tau;
      double mu_aff = 0.0;
      for (int i = 0; i < m_; ++i) {
        if (has_u_[i]) mu_aff += (su_[i] + alpha_p * dsu_[i]) * (zu_[i] + alpha_d * dzu_[i]);
        if (has_l_[i]) mu_aff += (sl_[i] + alpha_p * dsl_[i]) * (zl_[i] + alpha_d * dzl_[i]);
        corr_u_[i] = dsu_[i] * dzu_[i];
        corr_l_[i] = dsl_[i] * dzl_[i];
      }
      mu_aff /= n_sides_;
      double sigma = mu_ > 0.0 ? std::clamp(mu_aff / mu_, 0.0, 1.0) : 0.0;
      sigma = sigma * sigma * sigma;
      newton_direction(sigma * mu_, true);
      max_steps(alpha_p, alpha_d);
      alpha_p *= tau;
      alpha_d *= tau;
    } else {
      newton_direction(0.0, false);
    }

    x_.noalias() += alpha_p * dx_;
    for (int i = 0; i < m_; ++i) {
      if (row_type_[i] == RowType::equality) {
        y_[i] += alpha_d * dy_[i];
      } else if (row_type_[i] == RowType::inequality) {
        su_[i] += alpha_p * dsu_[i];
        sl_[i] += alpha_p * dsl_[i];
        zu_[i] += alpha_d * dzu_[i];
        zl_[i] += alpha_d * dzl_[i];
        y_[i] = zu_[i] - zl_[i];
      }
    }
    const double mu_prev = mu_;
    mu_ = complementarity();
    compute_scaled_residuals();

    // Proximal centres follow the iterate when its residual fell by 5 % (or meets the
    // tolerance); ρ and δ shrink with μ (by 10× per step without inequalities).
    const double mu_rate = mu_prev > 0.0 ? std::max(0.0, (mu_prev - mu_) / mu_prev) : 0.0;
    const bool ineq = n_sides_ > 0;
    if (dual_nr_ < 0.95 * prev_dual || dual_nr_ < settings_.eps_abs) {
      xi_ = x_;
      rho_ = std::max(reg_floor_, (ineq ? 1.0 - mu_rate : 0.1) * rho_);
    } else {
      ++no_primal_update_;
      rho_ = std::max(reg_floor_, (ineq ? 1.0 - 0.666 * mu_rate : 0.5) * rho_);
    }
    if (prim_nr_ < 0.95 * prev_prim || prim_nr_ < settings_.eps_abs) {
      lam_ = y_;
      nul_ = zl_;
      nuu_ = zu_;
      delta_ = std::max(reg_floor_, (ineq ? 1.0 - mu_rate : 0.1) * delta_);
    } else {
      ++no_dual_update_;
      delta_ = std::max(reg_floor_, (ineq ? 1.0 - 0.666 * mu_rate : 0.5) * delta_);
    }
    prev_prim = prim_nr_;
    prev_dual = dual_nr_;
  }
  finish(status, iter);
  return result_;
}

}  // namespace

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
  return std::make_unique<IpmSolver>(settings);
}

}  // namespace mpc
