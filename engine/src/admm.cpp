// ADMM QP solver, the OSQP algorithm (Stellato, Banjac, Goulart, Bemporad, Boyd 2020):
//   minimize ½ xᵀ P x + qᵀ x  subject to  A x = z,  l ≤ z ≤ u
// One iteration, with per-row step sizes ρ_i (R = diag(ρ)), σ > 0 and relaxation α ∈ (0, 2):
//   [P + σI   Aᵀ  ] [x̃ₖ₊₁]   [σ xₖ − q       ]
//   [A      −R⁻¹  ] [νₖ₊₁] = [zₖ − R⁻¹ yₖ    ]          (one LDLᵀ solve)
//   z̃ₖ₊₁ = zₖ + R⁻¹ (νₖ₊₁ − yₖ)
//   xₖ₊₁ = α x̃ₖ₊₁ + (1 − α) xₖ
//   zₖ₊₁ = Π_[l,u](α z̃ₖ₊₁ + (1 − α) zₖ + R⁻¹ yₖ)
//   yₖ₊₁ = yₖ + R (α z̃ₖ₊₁ + (1 − α) zₖ − zₖ₊₁)
// Termination (every check_interval iterations), with ‖·‖ = ‖·‖∞:
//   ‖A x − z‖ ≤ ε_abs + ε_rel max(‖A x‖, ‖z‖)
//   ‖P x + q + Aᵀ y‖ ≤ ε_abs + ε_rel max(‖P x‖, ‖Aᵀ y‖, ‖q‖)
// Infeasibility from the successive differences δy = yₖ₊₁ − yₖ, δx = xₖ₊₁ − xₖ:
//   primal: ‖Aᵀ δy‖ ≤ ε_pinf ‖δy‖ and uᵀ max(δy, 0) + lᵀ min(δy, 0) ≤ −ε_pinf ‖δy‖
//   dual:   ‖P δx‖ ≤ ε_dinf ‖δx‖, qᵀ δx ≤ −ε_dinf ‖δx‖, (A δx)_i within ±ε_dinf ‖δx‖ on finite sides
// The iterations run on the Ruiz-equilibrated problem (P̄ = c D P D, q̄ = c D q, Ā = E A D,
// [l̄, ū] = E [l, u], with x = D x̄, z = E⁻¹ z̄, y = E ȳ / c); residuals, tolerances,
// infeasibility tests and results use the original units. No solution polishing.
#include "ruiz.hpp"
#include "mpc/admm.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "mpc/error.hpp"
#include "mpc/ldl.hpp"

namespace mpc {

namespace {

constexpr double kRhoMin = 1e-6;            ///< ρ bounds; rows free on both sides use kRhoMin
constexpr double kRhoMax = 1e6;
constexpr double kRhoEqualityFactor = 1e3;  ///< ρ_i = 1e3 ρ on equality rows
constexpr double kEqualityTolerance = 1e-4; ///< a row with u_i − l_i ≤ this is an equality
constexpr double kDivisionFloor = 1e-30;    ///< guards the norm ratios of the ρ estimate
/// P + σI counts as positive semidefinite if its smallest LDLᵀ pivot is ≥ −this · max(1, max |P_jj|).
constexpr double kConvexityTolerance = 1e-9;


using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

enum class RowType : signed char { free_row, inequality, equality };

RowType classify(double l, double u) {
  if (l <= -kInfinity && u >= kInfinity) return RowType::free_row;
  if (u - l <= kEqualityTolerance) return RowType::equality;
  return RowType::inequality;
}

double inf_norm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

bool same_pattern(const SparseMatrix& a, const SparseMatrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || !a.isCompressed() || !b.isCompressed() ||
      a.nonZeros() != b.nonZeros()) {
    return false;
  }
  return std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr());
}

class AdmmSolver final : public QpSolver {
 public:
  explicit AdmmSolver(const AdmmSettings& settings) : settings_(settings) {}

  const char* name() const override { return "admm"; }
  SolveStatus setup(const Qp& qp) override;
  void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) override;
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                     const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  void warm_start(const Eigen::Ref<const Eigen::VectorXd>& x,
                  const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const QpResult& solve() override;
  const QpResult& result() const override { return result_; }

 private:
  bool ready() const { return setup_status_ == SolveStatus::unsolved; }
  /// ρ_i from the row types and ρ_; writes −1/ρ_i into K. No allocation.
  void set_rho_vector();
  /// Ruiz equilibration of qp_'s matrices into P̄, Ā (D_, E_, c_) and q̄. No allocation.
  void compute_scaling();
  /// q̄ = c D q. No allocation.
  void scale_q();
  /// [l̄, ū] = E [l, u], infinite bounds kept at ±kInfinity. No allocation.
  void scale_bounds();
  /// P block (P̄ + σI) and A blocks of K from P̄ and Ā. No allocation.
  void fill_kkt_values();
  /// Convexity check of P + σI and LDLᵀ of K; sets factor_ok_. No allocation.
  void factor();
  /// A x, P x, Aᵀ y, the residuals and the norms entering the tolerances. No allocation.
  void compute_residuals();
  bool converged() const;
  bool primal_infeasible();
  bool dual_infeasible();
  /// OSQP's ρ estimate; refactors if it moved by more than the tolerance. True if it did.
  bool adapt_rho();
  void finish(SolveStatus status, int iterations, Clock::time_point t0);

  AdmmSettings settings_;
  SolveStatus setup_status_ = SolveStatus::invalid_input;  ///< unsolved once setup succeeded
  QpResult result_;
  Qp qp_;
  int n_ = 0;
  int m_ = 0;

  // KKT matrix K = [P + σI, Aᵀ; A, −R⁻¹], upper triangle, (n + m) x (n + m), and where its
  // values come from.
  SparseMatrix K_;
  SparseMatrix P_sigma_;           ///< n x n, the leading block of K (same value prefix)
  std::vector<int> p_to_k_;        ///< nnz(P): value index in K
  std::vector<char> p_is_diag_;    ///< nnz(P): entry is on the diagonal (gets + σ)
  std::vector<int> a_to_k_;        ///< nnz(A): value index in K
  std::vector<int> rho_diag_k_;    ///< m: value index in K of −1/ρ_i
  SparseMatrix P_scaled_;          ///< n x n, P̄ = c D P D (upper, pattern of P)
  SparseMatrix A_scaled_;          ///< m x n, Ā = E A D (pattern of A)
  Eigen::VectorXd q_scaled_, l_scaled_, u_scaled_;  ///< n, m, m
  Eigen::VectorXd D_;              ///< n, variable scaling
  Eigen::VectorXd E_;              ///< m, constraint scaling
  double c_ = 1.0;                 ///< cost scaling
  Eigen::VectorXd col_norm_;       ///< n + m, equilibration workspace
  SparseLdl kkt_;
  SparseLdl p_check_;
  bool factor_ok_ = false;
  double convexity_floor_ = 0.0;   ///< −kConvexityTolerance · max(1, max |P_jj|)

  // Step sizes.
  double rho_ = 0.1;
  std::vector<RowType> row_type_;  ///< m
  Eigen::VectorXd rho_vec_;        ///< m, ρ_i
  Eigen::VectorXd rho_inv_;        ///< m, 1/ρ_i

  // Validity of the data changed since setup (checked at the update, reported by solve()).
  bool q_valid_ = true;
  bool bounds_valid_ = true;
  bool matrices_valid_ = true;
  bool warm_valid_ = true;

  // Iterates and workspace, all sized at setup.
  Eigen::VectorXd x_, z_, y_;                 ///< n, m, m (scaled: x̄, z̄, ȳ)
  Eigen::VectorXd x_prev_, z_prev_, y_prev_;  ///< n, m, m (scaled)
  Eigen::VectorXd xu_, zu_, yu_;              ///< n, m, m: x, z, y in the original units
  Eigen::VectorXd rhs_;                       ///< n + m, KKT right-hand side / solution
  Eigen::VectorXd Ax_, Px_, Aty_;             ///< m, n, n (original units)
  Eigen::VectorXd dx_, dy_;                   ///< n, m: δx, δy (original units)
  Eigen::VectorXd Pdx_, Adx_, Atdy_;          ///< n, m, n
  Eigen::VectorXd warm_x_, warm_y_;           ///< n, m (original units)
  bool warm_pending_ = false;
  bool have_solution_ = false;

  // Residuals and norms of the last compute_residuals().
  double prim_res_ = 0.0, dual_res_ = 0.0;
  double norm_Ax_ = 0.0, norm_z_ = 0.0, norm_Px_ = 0.0, norm_Aty_ = 0.0, norm_q_ = 0.0;
  int rho_updates_ = 0;
};

SolveStatus AdmmSolver::setup(const Qp& qp) {
  const auto t0 = Clock::now();
  factor_ok_ = false;
  have_solution_ = false;
  warm_pending_ = false;
  result_ = QpResult{};
  result_.x = Eigen::VectorXd::Zero(qp.P.cols());
  result_.y = Eigen::VectorXd::Zero(qp.A.rows());
  try {
    qp.validate();
  } catch (const InputError&) {
    setup_status_ = SolveStatus::invalid_input;
    result_.status = setup_status_;
    result_.setup_time = seconds_since(t0);
    return setup_status_;
  }
  qp_ = qp;
  n_ = qp.n();
  m_ = qp.m();
  const int n = n_;
  const int m = m_;
  const int nk = n + m;

  // Equilibration.
  P_scaled_ = qp_.P;
  A_scaled_ = qp_.A;
  q_scaled_ = Eigen::VectorXd::Zero(n);
  l_scaled_ = Eigen::VectorXd::Zero(m);
  u_scaled_ = Eigen::VectorXd::Zero(m);
  D_ = Eigen::VectorXd::Ones(n);
  E_ = Eigen::VectorXd::Ones(m);
  col_norm_ = Eigen::VectorXd::Zero(nk);
  compute_scaling();
  scale_q();
  scale_bounds();

  // Column counts of K: strictly-upper entries of P plus a diagonal; row i of A plus −1/ρ_i.
  std::vector<int> outer(static_cast<std::size_t>(nk) + 1, 0);
  const int* p_outer = qp_.P.outerIndexPtr();
  const int* p_inner = qp_.P.innerIndexPtr();
  const int* a_outer = qp_.A.outerIndexPtr();
  const int* a_inner = qp_.A.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    int c = 1;
    for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) c += p_inner[p] < j ? 1 : 0;
    outer[j + 1] = c;
  }
  for (int p = 0; p < a_outer[n]; ++p) ++outer[n + a_inner[p] + 1];
  for (int i = 0; i < m; ++i) ++outer[n + i + 1];
  for (int j = 0; j < nk; ++j) outer[j + 1] += outer[j];
  const int nnz_k = outer[nk];
  std::vector<int> inner(static_cast<std::size_t>(nnz_k), 0);
  std::vector<double> values(static_cast<std::size_t>(nnz_k), 0.0);  // filled after assembly

  p_to_k_.assign(static_cast<std::size_t>(p_outer[n]), 0);
  p_is_diag_.assign(static_cast<std::size_t>(p_outer[n]), 0);
  a_to_k_.assign(static_cast<std::size_t>(a_outer[n]), 0);
  rho_diag_k_.assign(static_cast<std::size_t>(m), 0);
  for (int j = 0; j < n; ++j) {
    int pos = outer[j];
    const int diag = outer[j + 1] - 1;  // rows are sorted, the diagonal comes last
    inner[diag] = j;
    for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) {
      if (p_inner[p] < j) {
        inner[pos] = p_inner[p];
        p_to_k_[p] = pos++;
      } else {
        p_to_k_[p] = diag;
        p_is_diag_[p] = 1;
      }
    }
  }
  {
    std::vector<int> next(outer.begin() + n, outer.end() - 1);  // column n + i of K = row i of A
    for (int j = 0; j < n; ++j) {
      for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
        const int slot = next[a_inner[p]]++;
        inner[slot] = j;
        a_to_k_[p] = slot;
      }
    }
    for (int i = 0; i < m; ++i) {
      const int slot = next[i];
      inner[slot] = n + i;
      rho_diag_k_[i] = slot;
    }
  }
  K_ = Eigen::Map<const SparseMatrix>(nk, nk, nnz_k, outer.data(), inner.data(), values.data());
  K_.makeCompressed();
  P_sigma_ = Eigen::Map<const SparseMatrix>(n, n, outer[n], outer.data(), inner.data(), values.data());
  P_sigma_.makeCompressed();
  fill_kkt_values();
  kkt_.analyze(K_);
  p_check_.analyze(P_sigma_);

  // Step sizes from the row types.
  rho_ = settings_.rho;
  row_type_.assign(static_cast<std::size_t>(m), RowType::inequality);
  for (int i = 0; i < m; ++i) row_type_[i] = classify(qp_.l[i], qp_.u[i]);
  rho_vec_.resize(m);
  rho_inv_.resize(m);
  set_rho_vector();

  // Workspace.
  x_ = Eigen::VectorXd::Zero(n);
  z_ = Eigen::VectorXd::Zero(m);
  y_ = Eigen::VectorXd::Zero(m);
  xu_ = Eigen::VectorXd::Zero(n);
  zu_ = Eigen::VectorXd::Zero(m);
  yu_ = Eigen::VectorXd::Zero(m);
  x_prev_ = Eigen::VectorXd::Zero(n);
  z_prev_ = Eigen::VectorXd::Zero(m);
  y_prev_ = Eigen::VectorXd::Zero(m);
  rhs_ = Eigen::VectorXd::Zero(nk);
  Ax_ = Eigen::VectorXd::Zero(m);
  Px_ = Eigen::VectorXd::Zero(n);
  Aty_ = Eigen::VectorXd::Zero(n);
  dx_ = Eigen::VectorXd::Zero(n);
  dy_ = Eigen::VectorXd::Zero(m);
  Pdx_ = Eigen::VectorXd::Zero(n);
  Adx_ = Eigen::VectorXd::Zero(m);
  Atdy_ = Eigen::VectorXd::Zero(n);
  warm_x_ = Eigen::VectorXd::Zero(n);
  warm_y_ = Eigen::VectorXd::Zero(m);
  result_.primal_infeasibility_certificate = Eigen::VectorXd::Zero(m);
  result_.dual_infeasibility_certificate = Eigen::VectorXd::Zero(n);
  q_valid_ = bounds_valid_ = matrices_valid_ = warm_valid_ = true;

  factor();
  setup_status_ = factor_ok_ ? SolveStatus::unsolved : SolveStatus::non_convex;
  result_.status = setup_status_;
  result_.setup_time = seconds_since(t0);
  return setup_status_;
}

void AdmmSolver::set_rho_vector() {
  double* k_values = K_.valuePtr();
  for (int i = 0; i < m_; ++i) {
    double r = rho_;
    if (row_type_[i] == RowType::free_row) r = kRhoMin;
    if (row_type_[i] == RowType::equality) r = kRhoEqualityFactor * rho_;
    rho_vec_[i] = r;
    rho_inv_[i] = 1.0 / r;
    k_values[rho_diag_k_[i]] = -1.0 / r;
  }
}

void AdmmSolver::compute_scaling() {
  detail::ruiz_equilibrate(qp_.P, qp_.A, qp_.q, settings_.scaling_iterations, true, P_scaled_, A_scaled_, D_, E_, c_,
                           col_norm_);
}

void AdmmSolver::scale_q() {
  for (int j = 0; j < n_; ++j) q_scaled_[j] = c_ * D_[j] * qp_.q[j];
}

void AdmmSolver::scale_bounds() {
  for (int i = 0; i < m_; ++i) {
    l_scaled_[i] = qp_.l[i] <= -kInfinity ? -kInfinity : E_[i] * qp_.l[i];
    u_scaled_[i] = qp_.u[i] >= kInfinity ? kInfinity : E_[i] * qp_.u[i];
  }
}

void AdmmSolver::fill_kkt_values() {
  double* k_values = K_.valuePtr();
  const double* p_val = P_scaled_.valuePtr();
  const double* a_val = A_scaled_.valuePtr();
  // Diagonal of K's P block starts from σ (a column of P may have no diagonal entry).
  for (int j = 0; j < n_; ++j) k_values[K_.outerIndexPtr()[j + 1] - 1] = settings_.sigma;
  double max_p_diag = 1.0;
  for (std::size_t p = 0; p < p_to_k_.size(); ++p) {
    if (p_is_diag_[p]) {
      k_values[p_to_k_[p]] += p_val[p];
      max_p_diag = std::max(max_p_diag, std::abs(p_val[p]));
    } else {
      k_values[p_to_k_[p]] = p_val[p];
    }
  }
  for (std::size_t p = 0; p < a_to_k_.size(); ++p) k_values[a_to_k_[p]] = a_val[p];
  convexity_floor_ = -kConvexityTolerance * max_p_diag;
}

void AdmmSolver::factor() {
  // P + σI must be positive (semi)definite up to rounding; the KKT matrix must then have
  // exactly n positive and m negative pivots (quasi-definite).
  factor_ok_ = false;
  if (!p_check_.factor(K_.valuePtr())) return;  // leading block: same value prefix as K
  for (double d : p_check_.d()) {
    if (d < convexity_floor_) return;
  }
  if (!kkt_.factor(K_.valuePtr())) return;
  factor_ok_ = kkt_.positive_pivots() == n_ && kkt_.negative_pivots() == m_;
}

void AdmmSolver::update_q(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!ready() && setup_status_ != SolveStatus::non_convex) return;
  if (q.size() != n_) {
    throw InputError("qp.q", "expected " + std::to_string(n_) + " entries, got " + std::to_string(q.size()));
  }
  qp_.q = q;
  q_valid_ = all_finite(qp_.q);
  scale_q();
}

void AdmmSolver::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                               const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!ready() && setup_status_ != SolveStatus::non_convex) return;
  if (l.size() != m_) throw InputError("qp.l", "expected " + std::to_string(m_) + " entries, got " + std::to_string(l.size()));
  if (u.size() != m_) throw InputError("qp.u", "expected " + std::to_string(m_) + " entries, got " + std::to_string(u.size()));
  qp_.l = l;
  qp_.u = u;
  bounds_valid_ = true;
  bool types_changed = false;
  for (int i = 0; i < m_; ++i) {
    const double li = qp_.l[i];
    const double ui = qp_.u[i];
    if (std::isnan(li) || std::isnan(ui) || li > ui || li >= kInfinity || ui <= -kInfinity) {
      bounds_valid_ = false;
      continue;
    }
    const RowType t = classify(li, ui);
    if (t != row_type_[i]) {
      row_type_[i] = t;
      types_changed = true;
    }
  }
  scale_bounds();
  if (types_changed) {
    set_rho_vector();
    factor();
  }
}

bool AdmmSolver::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (!ready() && setup_status_ != SolveStatus::non_convex) return false;
  if (!same_pattern(P_upper, qp_.P) || !same_pattern(A, qp_.A)) return false;
  // New values in the original data, then a new equilibration and the KKT values from it.
  std::copy(P_upper.valuePtr(), P_upper.valuePtr() + P_upper.nonZeros(), qp_.P.valuePtr());
  std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), qp_.A.valuePtr());
  matrices_valid_ = true;
  for (Eigen::Index p = 0; p < qp_.P.nonZeros(); ++p) matrices_valid_ = matrices_valid_ && std::isfinite(qp_.P.valuePtr()[p]);
  for (Eigen::Index p = 0; p < qp_.A.nonZeros(); ++p) matrices_valid_ = matrices_valid_ && std::isfinite(qp_.A.valuePtr()[p]);
  if (!matrices_valid_) return true;
  compute_scaling();
  scale_q();
  scale_bounds();
  fill_kkt_values();
  // The previous solution, kept as a warm start, in the new scaled units.
  for (int j = 0; j < n_; ++j) x_[j] = xu_[j] / D_[j];
  for (int i = 0; i < m_; ++i) y_[i] = c_ * yu_[i] / E_[i];
  factor();
  setup_status_ = factor_ok_ ? SolveStatus::unsolved : SolveStatus::non_convex;
  return true;
}

void AdmmSolver::warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (!ready() && setup_status_ != SolveStatus::non_convex) return;
  if (x.size() != n_) {
    throw InputError("admm.warm_start.x", "expected " + std::to_string(n_) + " entries, got " + std::to_string(x.size()));
  }
  if (y.size() != m_) {
    throw InputError("admm.warm_start.y", "expected " + std::to_string(m_) + " entries, got " + std::to_string(y.size()));
  }
  warm_x_ = x;
  warm_y_ = y;
  warm_valid_ = all_finite(warm_x_) && all_finite(warm_y_);
  warm_pending_ = true;
}

void AdmmSolver::compute_residuals() {
  // Iterates in the original units: x = D x̄, z = E⁻¹ z̄, y = E ȳ / c.
  for (int j = 0; j < n_; ++j) xu_[j] = D_[j] * x_[j];
  for (int i = 0; i < m_; ++i) {
    zu_[i] = z_[i] / E_[i];
    yu_[i] = E_[i] * y_[i] / c_;
  }
  const int* a_outer = qp_.A.outerIndexPtr();
  const int* a_inner = qp_.A.innerIndexPtr();
  const double* a_val = qp_.A.valuePtr();
  // A x (scatter over columns) and Aᵀ y (column dot products).
  Ax_.setZero();
  for (int j = 0; j < n_; ++j) {
    const double xj = xu_[j];
    double aty = 0.0;
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
      Ax_[a_inner[p]] += a_val[p] * xj;
      aty += a_val[p] * yu_[a_inner[p]];
    }
    Aty_[j] = aty;
  }
  symmetric_upper_multiply(qp_.P, xu_, Px_);
  prim_res_ = 0.0;
  for (int i = 0; i < m_; ++i) prim_res_ = std::max(prim_res_, std::abs(Ax_[i] - zu_[i]));
  dual_res_ = 0.0;
  for (int j = 0; j < n_; ++j) dual_res_ = std::max(dual_res_, std::abs(Px_[j] + qp_.q[j] + Aty_[j]));
  norm_Ax_ = inf_norm(Ax_);
  norm_z_ = inf_norm(zu_);
  norm_Px_ = inf_norm(Px_);
  norm_Aty_ = inf_norm(Aty_);
  norm_q_ = inf_norm(qp_.q);
}

bool AdmmSolver::converged() const {
  const double eps_prim = settings_.eps_abs + settings_.eps_rel * std::max(norm_Ax_, norm_z_);
  const double eps_dual = settings_.eps_abs + settings_.eps_rel * std::max({norm_Px_, norm_Aty_, norm_q_});
  return prim_res_ <= eps_prim && dual_res_ <= eps_dual;
}

bool AdmmSolver::primal_infeasible() {
  if (m_ == 0) return false;
  // δy projected onto the polar of the recession cone of [l, u]: no positive part where u is
  // infinite, no negative part where l is infinite.
  double norm_dy = 0.0;
  double support = 0.0;  // uᵀ max(δy, 0) + lᵀ min(δy, 0)
  for (int i = 0; i < m_; ++i) {
    double d = E_[i] * (y_[i] - y_prev_[i]) / c_;
    const bool u_inf = qp_.u[i] >= kInfinity;
    const bool l_inf = qp_.l[i] <= -kInfinity;
    if (u_inf) d = std::min(d, 0.0);
    if (l_inf) d = std::max(d, 0.0);
    dy_[i] = d;
    norm_dy = std::max(norm_dy, std::abs(d));
    if (d > 0.0) support += qp_.u[i] * d;
    if (d < 0.0) support += qp_.l[i] * d;
  }
  if (!(norm_dy > kDivisionFloor)) return false;
  const double eps = settings_.eps_prim_inf * norm_dy;
  if (!(support < -eps)) return false;
  const int* a_outer = qp_.A.outerIndexPtr();
  const int* a_inner = qp_.A.innerIndexPtr();
  const double* a_val = qp_.A.valuePtr();
  for (int j = 0; j < n_; ++j) {
    double s = 0.0;
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) s += a_val[p] * dy_[a_inner[p]];
    Atdy_[j] = s;
    if (std::abs(s) > eps) return false;
  }
  return true;
}

bool AdmmSolver::dual_infeasible() {
  double norm_dx = 0.0;
  double q_dx = 0.0;
  for (int j = 0; j < n_; ++j) {
    dx_[j] = D_[j] * (x_[j] - x_prev_[j]);
    norm_dx = std::max(norm_dx, std::abs(dx_[j]));
    q_dx += qp_.q[j] * dx_[j];
  }
  if (!(norm_dx > kDivisionFloor)) return false;
  const double eps = settings_.eps_dual_inf * norm_dx;
  if (!(q_dx < -eps)) return false;
  symmetric_upper_multiply(qp_.P, dx_, Pdx_);
  for (int j = 0; j < n_; ++j) {
    if (std::abs(Pdx_[j]) > eps) return false;
  }
  const int* a_outer = qp_.A.outerIndexPtr();
  const int* a_inner = qp_.A.innerIndexPtr();
  const double* a_val = qp_.A.valuePtr();
  Adx_.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) Adx_[a_inner[p]] += a_val[p] * dx_[j];
  }
  // A δx in the recession cone of [l, u]: ≥ 0 where l is finite, ≤ 0 where u is finite.
  for (int i = 0; i < m_; ++i) {
    if (qp_.u[i] < kInfinity && Adx_[i] > eps) return false;
    if (qp_.l[i] > -kInfinity && Adx_[i] < -eps) return false;
  }
  return true;
}

bool AdmmSolver::adapt_rho() {
  if (m_ == 0) return false;
  // Residuals and norms of the scaled problem, where ρ acts: Ā x̄ = E A x, z̄,
  // P̄ x̄ = c D P x, Āᵀ ȳ = c D Aᵀ y, q̄.
  double prim = 0.0, norm_Ax = 0.0, norm_z = 0.0;
  for (int i = 0; i < m_; ++i) {
    const double ax = E_[i] * Ax_[i];
    prim = std::max(prim, std::abs(ax - z_[i]));
    norm_Ax = std::max(norm_Ax, std::abs(ax));
    norm_z = std::max(norm_z, std::abs(z_[i]));
  }
  double dual = 0.0, norm_Px = 0.0, norm_Aty = 0.0, norm_q = 0.0;
  for (int j = 0; j < n_; ++j) {
    const double px = c_ * D_[j] * Px_[j];
    const double aty = c_ * D_[j] * Aty_[j];
    dual = std::max(dual, std::abs(px + aty + q_scaled_[j]));
    norm_Px = std::max(norm_Px, std::abs(px));
    norm_Aty = std::max(norm_Aty, std::abs(aty));
    norm_q = std::max(norm_q, std::abs(q_scaled_[j]));
  }
  const double prim_rel = prim / (std::max(norm_Ax, norm_z) + kDivisionFloor);
  const double dual_rel = dual / (std::max({norm_Px, norm_Aty, norm_q}) + kDivisionFloor);
  double rho_new = rho_ * std::sqrt(prim_rel / (dual_rel + kDivisionFloor));
  if (!std::isfinite(rho_new)) return false;
  rho_new = std::clamp(rho_new, kRhoMin, kRhoMax);
  const double tol = settings_.adaptive_rho_tolerance;
  if (rho_new <= tol * rho_ && rho_new * tol >= rho_) return false;
  const double rho_old = rho_;
  rho_ = rho_new;
  set_rho_vector();
  factor();
  if (!factor_ok_) {
    // Quasi-definiteness holds for every ρ > 0 in exact arithmetic; keep the old ρ if rounding
    // says otherwise.
    rho_ = rho_old;
    set_rho_vector();
    factor();
    return false;
  }
  ++rho_updates_;
  return true;
}

void AdmmSolver::finish(SolveStatus status, int iterations, Clock::time_point t0) {
  result_.status = status;
  result_.iterations = iterations;
  result_.x = xu_;
  result_.y = yu_;
  result_.objective = qp_.objective(xu_);
  result_.primal_residual = prim_res_;
  result_.dual_residual = dual_res_;
  result_.rho_updates = rho_updates_;
  result_.primal_infeasibility_certificate.setZero();
  result_.dual_infeasibility_certificate.setZero();
  if (status == SolveStatus::primal_infeasible) {
    result_.primal_infeasibility_certificate = dy_ / dy_.lpNorm<Eigen::Infinity>();
  }
  if (status == SolveStatus::dual_infeasible) {
    result_.dual_infeasibility_certificate = dx_ / dx_.lpNorm<Eigen::Infinity>();
  }
  // Reuse as the next start only an iterate that is not running off to infinity.
  have_solution_ = status == SolveStatus::solved || status == SolveStatus::solved_inaccurate ||
                   status == SolveStatus::max_iterations || status == SolveStatus::time_limit;
  result_.solve_time = seconds_since(t0);
}

const QpResult& AdmmSolver::solve() {
  const auto t0 = Clock::now();
  rho_updates_ = 0;
  result_.iterations = 0;
  result_.rho_updates = 0;
  if (!ready()) {
    result_.status = setup_status_;
    result_.solve_time = seconds_since(t0);
    return result_;
  }
  if (!q_valid_ || !bounds_valid_ || !matrices_valid_ || !warm_valid_) {
    result_.status = SolveStatus::invalid_input;
    warm_pending_ = false;
    warm_valid_ = true;
    result_.solve_time = seconds_since(t0);
    return result_;
  }
  if (!factor_ok_) {
    result_.status = SolveStatus::non_convex;
    result_.solve_time = seconds_since(t0);
    return result_;
  }

  // Starting point: an explicit warm start, else the previous solution, else zero; z = A x.
  const bool warm = warm_pending_ || (settings_.warm_start && have_solution_);
  if (warm_pending_) {
    for (int j = 0; j < n_; ++j) x_[j] = warm_x_[j] / D_[j];
    for (int i = 0; i < m_; ++i) y_[i] = c_ * warm_y_[i] / E_[i];
    warm_pending_ = false;
  }
  if (warm) {
    compute_residuals();
    for (int i = 0; i < m_; ++i) z_[i] = E_[i] * Ax_[i];  // z̄ = Ā x̄
  } else {
    x_.setZero();
    z_.setZero();
    y_.setZero();
  }

  const int n = n_;
  const int m = m_;
  const double sigma = settings_.sigma;
  const double alpha = settings_.alpha;
  const int max_iter = settings_.max_iter;
  const int check_interval = settings_.check_interval;
  const int rho_interval = settings_.adaptive_rho_interval;
  const double* q = q_scaled_.data();
  const double* l = l_scaled_.data();
  const double* u = u_scaled_.data();

  SolveStatus status = SolveStatus::unsolved;
  bool residuals_current = false;
  int iter = 0;
  while (iter < max_iter) {
    ++iter;
    x_.swap(x_prev_);
    z_.swap(z_prev_);
    y_prev_ = y_;
    const double* rho = rho_vec_.data();
    const double* rho_inv = rho_inv_.data();

    // Right-hand side [σ xₖ − q; zₖ − R⁻¹ yₖ], then [x̃; ν] = K⁻¹ rhs.
    for (int j = 0; j < n; ++j) rhs_[j] = sigma * x_prev_[j] - q[j];
    for (int i = 0; i < m; ++i) rhs_[n + i] = z_prev_[i] - rho_inv[i] * y_[i];
    kkt_.solve_in_place(rhs_);

    for (int j = 0; j < n; ++j) x_[j] = alpha * rhs_[j] + (1.0 - alpha) * x_prev_[j];
    for (int i = 0; i < m; ++i) {
      const double z_tilde = z_prev_[i] + rho_inv[i] * (rhs_[n + i] - y_[i]);
      const double z_relaxed = alpha * z_tilde + (1.0 - alpha) * z_prev_[i];
      const double zi = std::clamp(z_relaxed + rho_inv[i] * y_[i], l[i], u[i]);
      z_[i] = zi;
      y_[i] += rho[i] * (z_relaxed - zi);
    }
    residuals_current = false;

    const bool check = iter % check_interval == 0 || iter == max_iter;
    const bool adapt = settings_.adaptive_rho && iter % rho_interval == 0;
    if (check || adapt) {
      compute_residuals();
      residuals_current = true;
    }
    if (check) {
      if (converged()) {
        status = SolveStatus::solved;
        break;
      }
      if (primal_infeasible()) {
        status = SolveStatus::primal_infeasible;
        break;
      }
      if (dual_infeasible()) {
        status = SolveStatus::dual_infeasible;
        break;
      }
    }
    if (adapt && iter < max_iter) adapt_rho();
    if (settings_.time_limit > 0.0 && seconds_since(t0) > settings_.time_limit) {
      status = SolveStatus::time_limit;
      break;
    }
  }
  if (status == SolveStatus::unsolved) status = SolveStatus::max_iterations;
  if (!residuals_current) compute_residuals();
  finish(status, iter, t0);
  return result_;
}

}  // namespace

std::vector<std::string> AdmmSettings::validate() const {
  std::vector<std::string> out;
  auto bad = [&](const char* field, const std::string& rule, double got) {
    out.push_back(std::string("admm.") + field + ": " + rule + ", got " + num(got));
  };
  if (!(rho > 0.0) || !std::isfinite(rho)) bad("rho", "must be > 0", rho);
  if (!(sigma > 0.0) || !std::isfinite(sigma)) bad("sigma", "must be > 0", sigma);
  if (!(alpha > 0.0 && alpha < 2.0)) bad("alpha", "must be in (0, 2)", alpha);
  if (!(eps_abs >= 0.0) || !std::isfinite(eps_abs)) bad("eps_abs", "must be >= 0", eps_abs);
  if (!(eps_rel >= 0.0) || !std::isfinite(eps_rel)) bad("eps_rel", "must be >= 0", eps_rel);
  if (eps_abs == 0.0 && eps_rel == 0.0) {
    out.push_back("admm.eps_abs: eps_abs and eps_rel must not both be 0");
  }
  if (!(eps_prim_inf >= 0.0) || !std::isfinite(eps_prim_inf)) bad("eps_prim_inf", "must be >= 0", eps_prim_inf);
  if (!(eps_dual_inf >= 0.0) || !std::isfinite(eps_dual_inf)) bad("eps_dual_inf", "must be >= 0", eps_dual_inf);
  if (max_iter < 1) bad("max_iter", "must be >= 1", max_iter);
  if (check_interval < 1) bad("check_interval", "must be >= 1", check_interval);
  if (!(time_limit >= 0.0)) bad("time_limit", "must be >= 0 (0 = none)", time_limit);
  if (scaling_iterations < 0) bad("scaling_iterations", "must be >= 0", scaling_iterations);
  if (adaptive_rho_interval < 1) bad("adaptive_rho_interval", "must be >= 1", adaptive_rho_interval);
  if (!(adaptive_rho_tolerance > 1.0) || !std::isfinite(adaptive_rho_tolerance)) {
    bad("adaptive_rho_tolerance", "must be > 1", adaptive_rho_tolerance);
  }
  return out;
}

std::unique_ptr<QpSolver> make_admm_solver(const AdmmSettings& settings) {
  const auto problems = settings.validate();
  if (!problems.empty()) {
    const std::string& first = problems.front();
    const auto colon = first.find(": ");
    std::string what = first.substr(colon + 2);
    for (std::size_t i = 1; i < problems.size(); ++i) what += "; " + problems[i];
    throw InputError(first.substr(0, colon), what);
  }
  return std::make_unique<AdmmSolver>(settings);
}

}  // namespace mpc
