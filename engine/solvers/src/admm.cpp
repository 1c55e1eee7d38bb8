// ADMM QP solver, the OSQP algorithm (Stellato, Banjac, Goulart, Bemporad, Boyd 2020):
//   minimize ½ xᵀ P x + qᵀ x  subject to  A x = z,  l ≤ z ≤ u
// Rows with both bounds infinite constrain nothing: they are dropped at setup and the
// iteration runs on the m_k kept rows (their y is 0 in the result).
// One iteration, with per-row step sizes ρ_i (R = diag(ρ)), σ > 0 and relaxation α ∈ (0, 2):
//   [P + σI   Aᵀ  ] [x̃ₖ₊₁]   [σ xₖ − q       ]
//   [A      −R⁻¹  ] [νₖ₊₁] = [zₖ − R⁻¹ yₖ    ]          (one LDLᵀ solve)
// (with the MPC stage layout and stages of stage_solver_min_block variables or more, one solve of
// the reduced, block-tridiagonal P̄ + σI + Āᵀ R Ā by its block Cholesky factor: stage_kkt.hpp)
//   z̃ₖ₊₁ = zₖ + R⁻¹ (νₖ₊₁ − yₖ)
//   xₖ₊₁ = α x̃ₖ₊₁ + (1 − α) xₖ
//   zₖ₊₁ = Π_[l,u](α z̃ₖ₊₁ + (1 − α) zₖ + R⁻¹ yₖ)
//   yₖ₊₁ = yₖ + R (α z̃ₖ₊₁ + (1 − α) zₖ − zₖ₊₁)
// Termination (every check_interval iterations, and after the first one of a warm start),
// with ‖·‖ = ‖·‖∞:
//   ‖A x − z‖ ≤ ε_abs + ε_rel max(‖A x‖, ‖z‖)
//   ‖P x + q + Aᵀ y‖ ≤ ε_abs + ε_rel max(‖P x‖, ‖Aᵀ y‖, ‖q‖)
// Infeasibility from the successive differences δy = yₖ₊₁ − yₖ, δx = xₖ₊₁ − xₖ:
//   primal: ‖Aᵀ δy‖ ≤ ε_pinf ‖δy‖ and uᵀ max(δy, 0) + lᵀ min(δy, 0) ≤ −ε_pinf ‖δy‖
//   dual:   ‖P δx‖ ≤ ε_dinf ‖δx‖, qᵀ δx ≤ −ε_dinf ‖δx‖, (A δx)_i within ±ε_dinf ‖δx‖ on finite sides
// The iterations run on the Ruiz-equilibrated problem (P̄ = c D P D, q̄ = c D q, Ā = E A D,
// [l̄, ū] = E [l, u], with x = D x̄, z = E⁻¹ z̄, y = E ȳ / c); residuals, tolerances,
// infeasibility tests and results use the original units.
//
// Polishing (settings.polish), on a solved result: the active set is guessed from ȳ
// (lower-active ȳ_i < −δ, upper-active ȳ_i > δ, equality rows always), and
//   [P̄ + δI   Ā_actᵀ] [x̄]   [−q̄   ]
//   [Ā_act    −δI   ] [ȳ_act] = [b_act]     (b = l̄ or ū of the active side; inactive ȳ_i = 0)
// is solved with polish_refine_iter steps of iterative refinement against the unregularised
// matrix. It uses the pattern of the ADMM KKT matrix (inactive rows decoupled with zero
// entries and a −1 pivot), so it allocates nothing. The polished point is taken only if its
// residuals are no larger than ADMM's (or below 1e-10) and its y has the active sides' signs.
//
// Early polishing (settings.early_polish): at a check within early_polish_factor × the
// tolerances, the active set is guessed as OSQP's polishing does (lower-active
// z̄_i − l̄_i < −ȳ_i, upper-active ū_i − z̄_i < ȳ_i, equality rows always); when the guess equals
// the previous check's and was not tried yet, the KKT system above is solved on it. A point that
// meets the termination tolerances (with its own norms) and whose y has the active sides' signs
// is an exact KKT point up to the tolerances: it ends the solve (polished, exact objective).
// ADMM's slow tail on binding MPC problems (many active boxes) is cut off where the active set
// has settled. One more attempt is made on the converged iterate's set.
// A rejected early point (a residual above its tolerance or a multiplier of the wrong sign)
// gets up to polish_corrections primal-dual active-set steps: active rows with the wrong sign
// leave, inactive rows the point violates join on the violated side, and the system is solved
// again; an ADMM point at 1e-4 often guesses a weakly active box wrongly, and the step repairs it.
// The correction rounds decide on the unrefined solve; the set that needs no more correction is
// solved again with refinement on its factorization (an attempt on the cached factorization
// refines at once). With warm_polish a warm-started solve also tries its first check's guess
// this way when that needs a factorization: a closed loop whose active set moves by a few rows
// per step is solved by a few corrections from the previous step's set.
// The polishing matrix depends only on which rows are active, so its factorization is kept
// across solves until the matrices change; an attempt on the same rows costs one solve with
// refinement. A short (warm-started) solve therefore tries polishing at each of its checks and
// at its end whenever the guessed rows are the cached ones: a closed loop whose active set
// holds ends each step on an exact KKT point for about the price of a few KKT solves.
//
// Anderson acceleration (settings.anderson_memory = M > 0), type II on the map
// g: s = (x̄, z̄, R⁻¹ȳ) ↦ the plain iterate: with f = g(s) − s and the last M differences
// ΔF, ΔG of f and g, γ = argmin ‖f − ΔF γ‖₂ (normal equations, λ = 1e-10 · mean ‖Δf‖²,
// Cholesky) and the next state is g − ΔG γ. The history restarts at each solve, each ρ change
// and when ‖f‖₂ exceeds 100× its best since the restart; the acceleration stops for the rest
// of a solve whose residuals (over their tolerances) fail to shrink by 0.8 within 50 iterations, which
// then restarts from its starting point as plain ADMM (on an infeasible problem the residuals
// stall, and the infeasibility tests need the plain iterates' path). Checks (termination, infeasibility, ρ estimate, active-set guesses) always see the
// plain iterate g.
//
// Solves that end within their first kLongSolveChecks checks (a warm start near the answer)
// run plain ADMM: acceleration and polishing attempts start after them.
//
// Statuses at the iteration or time limit: solved_inaccurate if both residuals are within
// 10× their tolerances, else max_iterations / time_limit.
//
// Shifted warm start (made with the MPC stage layout, settings.shift_warm_start): when the
// previous solution is reused after update_q/update_bounds, it is also moved one stage
// earlier (q_k ← q_{k+1}, u_k ← u_{k+1}, each row block's y ← the next block's; the last
// input and multipliers kept, q_N ← A q_N + B u_{N−1} + c), the previous plan seen from the
// next sampling instant. That fits a plan moving in absolute time (a tracked reference); a
// loop at rest keeps a plan shaped by the time to go, which the unshifted point fits. The solve starts from whichever of the two has
// the smaller scaled residual max(‖Ā x̄ − Π(Ā x̄)‖∞, ‖P̄ x̄ + q̄ + Āᵀ ȳ‖∞).
#include "ruiz.hpp"
#include "solver_base.hpp"
#include "sparse_kkt.hpp"
#include "stage_kkt.hpp"
#include "mpc/solvers/admm.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "mpc/common/error.hpp"
#include "mpc/linalg/ldl.hpp"

namespace mpc {

namespace {

constexpr double kRhoMin = 1e-6;            ///< ρ bounds; rows free on both sides use kRhoMin
constexpr double kRhoMax = 1e6;
constexpr double kRhoEqualityFactor = 1e3;  ///< ρ_i = 1e3 ρ on equality rows
constexpr double kEqualityTolerance = 1e-4; ///< a row with u_i − l_i ≤ this is an equality
constexpr double kDivisionFloor = 1e-30;    ///< guards the norm ratios of the ρ estimate
/// P + σI counts as positive semidefinite if its smallest LDLᵀ pivot is ≥ −this · max(1, max |P_jj|).
constexpr double kConvexityTolerance = 1e-9;
constexpr double kInaccurateFactor = 10.0;  ///< solved_inaccurate: residuals within this × tolerance
constexpr int kLongSolveChecks = 2;            ///< acceleration and final polish after this many checks
constexpr int kAndersonStallIterations = 50;  ///< residual progress is tested over this many iterations
constexpr double kAndersonProgress = 0.8;       ///< ... and must shrink by this factor
constexpr double kAndersonRestart = 1e4;        ///< restart when ‖f‖² exceeds this × its best
constexpr double kAndersonRegularization = 1e-10; ///< λ of the normal equations, × mean ‖Δf‖²
constexpr double kPolishAcceptFloor = 1e-10;  ///< polished residuals below this are always good enough
constexpr double kPolishRefineStop = 1e-10;   ///< polishing refinement: residual at rounding level, relative
constexpr double kPolishRefineTolerance = 1e-6;  ///< ... and at most this × eps_abs
constexpr double kPolishExact = 1e-9;         ///< an exact polished point: primal residual, relative
constexpr double kPolishSignTolerance = 1e-9; ///< wrong-sign y allowed, relative to max(1, ‖y‖∞)

using detail::KktResiduals;
using detail::RowType;

/// The stage solver's row classes (row_class_; StageKkt weighs each class by one factor).
enum RowClass : int { kClassInequality = 0, kClassEquality = 1, kClassFree = 2 };
static_assert(detail::StageKkt::kClasses == 3, "one StageKkt class per RowClass");

std::array<double, detail::StageKkt::kClasses> class_weights(double inequality, double equality, double free_rows) {
  std::array<double, detail::StageKkt::kClasses> w{};
  w[kClassInequality] = inequality;
  w[kClassEquality] = equality;
  w[kClassFree] = free_rows;
  return w;
}

RowType classify(double l, double u) {
  if (l <= -kInfinity && u >= kInfinity) return RowType::free_row;
  if (u - l <= kEqualityTolerance) return RowType::equality;
  return RowType::inequality;
}

double inf_norm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

/// max(0, max_i |v_i| over the entries that are numbers): what a loop r = std::max(r, |v_i|) from
/// r = 0 gives, NaN entries included, as a vectorized reduction (a loop's is not, without
/// reassociation). No allocation.
template <typename Derived>
double max_abs(const Eigen::ArrayBase<Derived>& v) {
  return v.size() == 0 ? 0.0 : std::max(0.0, v.abs().template maxCoeff<Eigen::PropagateNumbers>());
}

/// y = M x and w = Mᵀ v for a CSC M in one pass over its entries. No allocation.
void multiply_both(const SparseMatrix& M, const Eigen::VectorXd& x, const Eigen::VectorXd& v, Eigen::VectorXd& y,
                   Eigen::VectorXd& w) {
  const int* outer = M.outerIndexPtr();
  const int* inner = M.innerIndexPtr();
  const double* val = M.valuePtr();
  y.setZero();
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    const double xj = x[j];
    double s = 0.0;
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      y[inner[p]] += val[p] * xj;
      s += val[p] * v[inner[p]];
    }
    w[j] = s;
  }
}

/// The z and y steps of one iteration (the file comment) from ν: z̃ = z + R⁻¹ (ν − y), its
/// relaxation z_r = α z̃ + (1 − α) z, z ← Π_[l,u](z_r + R⁻¹ y), y ← y + R (z_r − z). The arrays
/// are distinct (restrict): the loop over seven of them is vectorized, where the compiler's
/// runtime alias checks do not cover that many and the loop stayed scalar. No allocation.
inline void update_zy(int m, double alpha, const double* __restrict nu, const double* __restrict rho,
                      const double* __restrict rho_inv, const double* __restrict l, const double* __restrict u,
                      double* __restrict z, double* __restrict y) {
  for (int i = 0; i < m; ++i) {
    const double z_tilde = z[i] + rho_inv[i] * (nu[i] - y[i]);
    const double z_relaxed = alpha * z_tilde + (1.0 - alpha) * z[i];
    const double zi = std::clamp(z_relaxed + rho_inv[i] * y[i], l[i], u[i]);
    y[i] += rho[i] * (z_relaxed - zi);
    z[i] = zi;
  }
}

/// out_i = v_i on the active rows (active_i ≠ 0), else 0. Distinct arrays (restrict): a loop
/// over members with a signed char array among them stays scalar. No allocation.
inline void active_part(int m, const signed char* __restrict active, const double* __restrict v,
                        double* __restrict out) {
  for (int i = 0; i < m; ++i) out[i] = active[i] != 0 ? v[i] : 0.0;
}

/// δy (original units: E (y − y_prev) / c) on the polar of the recession cone of [l, u] (no
/// positive part where u is infinite, no negative part where l is infinite), and each row's term
/// of uᵀ max(δy, 0) + lᵀ min(δy, 0). Distinct arrays (restrict): vectorized. No allocation.
inline void polar_difference(int m, double c, const double* __restrict e, const double* __restrict y,
                             const double* __restrict y_prev, const double* __restrict l,
                             const double* __restrict u, double* __restrict dy, double* __restrict support) {
  for (int i = 0; i < m; ++i) {
    double d = e[i] * (y[i] - y_prev[i]) / c;
    if (u[i] >= kInfinity) d = std::min(d, 0.0);
    if (l[i] <= -kInfinity) d = std::max(d, 0.0);
    dy[i] = d;
    support[i] = d > 0.0 ? u[i] * d : (d < 0.0 ? l[i] * d : 0.0);
  }
}

class AdmmSolver final : public detail::SolverBase {
 public:
  AdmmSolver(const AdmmSettings& settings, const MpcProblem* problem)
      : SolverBase(AdmmInfo{}, settings.max_iter + 1), settings_(settings) {
    if (problem) {
      layout_ = SparseLayout{problem->nx(), problem->nu(), problem->horizon};
      model_ = problem->model;
      if (model_.c.size() != layout_.nx) model_.c = Eigen::VectorXd::Zero(layout_.nx);
      has_layout_ = true;
    }
  }

  const char* name() const override { return "admm"; }
  SolveStatus setup(const Qp& qp) override;
  void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) override;
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                     const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  const QpResult& solve() override;

 private:
  /// Kept rows (not free on both sides) of qp_, A_k, equilibration, KKT pattern, analyses and
  /// workspace. Allocates: called by setup() and when a free row gets a finite bound.
  void build_structure();
  /// ρ_i from the row types and ρ_; writes −1/ρ_i into K. No allocation.
  void set_rho_vector();
  /// Ruiz equilibration of P and A_k into P̄, Ā (D_, E_, c_) and q̄. No allocation.
  void compute_scaling();
  /// q̄ = c D q, and ‖q‖∞. No allocation.
  void scale_q();
  /// [l_k, u_k] gathered from qp_, [l̄, ū] = E [l_k, u_k], infinite bounds kept at ±kInfinity.
  void scale_bounds();
  /// P block (P̄ + σI) and A blocks of K from P̄ and Ā. No allocation.
  void fill_kkt_values();
  /// Convexity check of P + σI and LDLᵀ of K (or the stage factorization); sets factor_ok_.
  /// No allocation.
  void factor();
  /// rhs_ ← K⁻¹ rhs_: the sparse LDLᵀ, or with the stage solver the reduced system
  /// (P̄ + σI + Āᵀ R Ā) x̃ = r_x + Āᵀ R r_z, ν = R (Ā x̃ − r_z). No allocation.
  void kkt_solve();
  /// Row classes of the stage solver from row_type_ and its Gram matrices. No allocation.
  void set_stage_rows();
  /// Ā x̄ and Āᵀ ȳ (scaled units): the stage blocks' dense products on the stage path, else
  /// A_scaled_'s entries.
  void scaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, Eigen::VectorXd& Ax,
                       Eigen::VectorXd& Aty);
  /// A x and Aᵀ y in the original units for x = D x̄ (xu), y = E ȳ / c (yu): on the stage path
  /// from the scaled products (A x = E⁻¹ Ā x̄, Aᵀ y = D⁻¹ Āᵀ ȳ / c), else from A's entries.
  void unscaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, const Eigen::VectorXd& xu,
                         const Eigen::VectorXd& yu, Eigen::VectorXd& Ax, Eigen::VectorXd& Aty);
  /// Original-unit iterates from the scaled ones, A x, P x, Aᵀ y, the residuals and the norms
  /// entering the tolerances. No allocation.
  void compute_residuals();
  /// Residuals within `factor` × their tolerances.
  bool converged(double factor = 1.0) const;
  /// max(r_prim / ε_prim, r_dual / ε_dual) of the last compute_residuals().
  double residual_ratio() const;
  bool primal_infeasible();
  bool dual_infeasible();
  /// OSQP's ρ estimate; refactors if it moved by more than the tolerance. True if it did.
  bool adapt_rho();
  /// x̄, ȳ from the previous result moved one stage earlier (see the file comment).
  void shifted_start();
  /// z̄ = Π(Ā x̄) for the current x̄, and max(‖Ā x̄ − z̄‖∞, ‖P̄ x̄ + q̄ + Āᵀ ȳ‖∞), the scaled
  /// residual a start point begins with. No allocation.
  double start_residual();
  /// The polishing step of the file comment; true if the polished point was taken.
  /// early: on the active set in active_ (from guess_active_set), accepted if it meets the
  /// tolerances; else on the set guessed from ȳ, accepted if no worse than the ADMM point.
  bool polish(bool early = false);
  /// One polishing solve on active_ (the cached factorization if it fits): accepted (the point
  /// became the iterate), inexact (strict only: within the tolerances and signs but not exact),
  /// rejected (residuals or signs) or failed (factorization, non-finite point). Unless accepted
  /// or failed, pol_x_, pol_y_, pol_Ax_ hold the point and take_polished() can still take it.
  /// A point within the tolerances on a nearly right set (a weakly violated inactive row) is
  /// not exact; with corrections left it is corrected instead of taken.
  /// strict (an early attempt with corrections left): accepted only as an exact point, primal
  /// residual within kPolishExact, not merely within the tolerances.
  /// refine_iter: iterative refinement steps of the solve (the correction rounds use 0).
  enum class PolishOutcome { accepted, inexact, rejected, failed };
  PolishOutcome polish_once(bool early, bool strict, int refine_iter);
  /// The point of the last polish_once() becomes the solution and the next solve's start.
  void take_polished();
  /// OSQP's active-set guess into active_: lower-active z̄_i − l̄_i < −ȳ_i, upper-active
  /// ū_i − z̄_i < ȳ_i, equality rows always. True if it equals the previous guess.
  bool guess_active_set();
  /// The iteration record of the last compute_residuals() (when recording).
  void record_iteration(int iteration);
  void finish(SolveStatus status, int iterations);

  AdmmSettings settings_;
  AdmmInfo& info_admm_ = std::get<AdmmInfo>(info_);
  SparseLayout layout_;
  LinearModel model_;  ///< the MPC model q_{k+1} = A q_k + B u_k + c (with the layout)
  bool has_layout_ = false;
  Qp qp_;
  int mk_ = 0;  ///< kept rows

  // Kept rows.
  std::vector<int> kept_;          ///< mk: row of A of kept row i
  std::vector<int> row_slot_;      ///< m: kept index of a row of A, −1 if dropped
  std::vector<int> a_to_ak_;       ///< nnz(A): value index in A_k, −1 if the row is dropped
  SparseMatrix Ak_;                ///< mk x n, kept rows of A (original units)
  Eigen::VectorXd lk_, uk_;        ///< mk, their bounds

  // KKT matrix K = [P + σI, Aᵀ; A, −R⁻¹] on the kept rows, (n + mk) x (n + mk), and where its
  // values come from (K_.p_slot: nnz(P), a diagonal entry gets + σ; K_.a_slot: nnz(A_k);
  // K_.diag[n + i]: −1/ρ_i).
  detail::KktMatrix K_;
  SparseMatrix P_scaled_;          ///< n x n, P̄ = c D P D (upper, pattern of P)
  SparseMatrix A_scaled_;          ///< mk x n, Ā = E A_k D (pattern of A_k)
  Eigen::VectorXd q_scaled_, l_scaled_, u_scaled_;  ///< n, mk, mk
  Eigen::VectorXd D_;              ///< n, variable scaling
  Eigen::VectorXd E_;              ///< mk, constraint scaling
  Eigen::VectorXd D_inv_, E_inv_;  ///< n, mk
  double c_ = 1.0;                 ///< cost scaling
  Eigen::VectorXd col_norm_;       ///< n + mk, equilibration workspace
  SparseLdl kkt_;
  SparseLdl p_check_;
  detail::StageKkt stage_kkt_;     ///< the KKT solve over the MPC stages (use_stage_)
  bool use_stage_ = false;
  std::vector<int> row_class_;     ///< mk: the stage solver's ρ class of each row
  bool factor_ok_ = false;
  double convexity_floor_ = 0.0;   ///< −kConvexityTolerance · max(1, max |P_jj|)

  // Step sizes.
  double rho_ = 0.1;
  std::vector<RowType> row_type_;  ///< mk
  Eigen::VectorXd rho_vec_;        ///< mk, ρ_i
  Eigen::VectorXd rho_inv_;        ///< mk, 1/ρ_i

  bool data_updated_ = false;      ///< update_q / update_bounds since the last solve

  // Iterates and workspace, all sized at setup.
  Eigen::VectorXd x_, z_, y_;                 ///< n, mk, mk (scaled: x̄, z̄, ȳ)
  Eigen::VectorXd x_prev_, z_prev_, y_prev_;  ///< n, mk, mk (scaled)
  Eigen::VectorXd xu_, zu_, yu_;              ///< n, mk, mk: x, z, y in the original units
  Eigen::VectorXd rhs_;                       ///< n + mk, KKT right-hand side / solution
  Eigen::VectorXd Ax_, Px_, Aty_;             ///< mk, n, n (original units)
  Eigen::VectorXd dx_, dy_;                   ///< n, mk: δx, δy (original units)
  Eigen::VectorXd dy_support_;                ///< mk: the rows' terms of uᵀ max(δy, 0) + lᵀ min(δy, 0)
  Eigen::VectorXd Pdx_, Adx_, Atdy_;          ///< n, mk, n
  Eigen::VectorXd shift_x_, shift_y_;         ///< n, m: shifted previous solution (original units)

  // Anderson acceleration of the iteration s = (x̄, z̄, R⁻¹ȳ) ↦ g(s) (sized at setup).
  /// Empties the history (a new solve, or a new ρ changing the map).
  void anderson_reset() { aa_count_ = 0; aa_head_ = 0; aa_have_prev_ = false; aa_best_ = kInfinity; }
  /// After a plain step from aa_s_: s ← g − ΔG γ with γ = argmin ‖f − ΔF γ‖₂, f = g − s. No allocation.
  void anderson_step();
  int aa_dim_ = 0;
  Eigen::VectorXd aa_s_, aa_g_, aa_f_, aa_g_prev_, aa_f_prev_;  ///< aa_dim_ = n + 2 mk
  Eigen::MatrixXd aa_dF_, aa_dG_;             ///< aa_dim_ x memory, ring buffers of differences
  Eigen::MatrixXd aa_gram_;                   ///< memory x memory, ΔFᵀΔF
  Eigen::MatrixXd aa_chol_;                   ///< memory x memory, its regularised Cholesky factor
  Eigen::VectorXd aa_gamma_;                  ///< memory
  int aa_count_ = 0, aa_head_ = 0;
  bool aa_have_prev_ = false;
  double aa_best_ = 0.0;                      ///< smallest ‖f‖² since the last reset
  double aa_mile_ratio_ = 0.0;                ///< residual_ratio() at the last progress test
  int aa_mile_iter_ = 0;                      ///< iteration of the last progress test
  Eigen::VectorXd x_start_, z_start_, y_start_;  ///< n, mk, mk: the solve's starting point

  // Polishing workspace (sized at setup when polish is on).
  SparseLdl polish_ldl_;
  /// With use_stage_ and every non-equality row exactly one entry (the boxes of the MPC layout),
  /// polishing solves K̂ by the stage structure instead: eliminating the active multipliers
  /// leaves (P̄ + δI + Ā_actᵀ Ā_act / δ) x = r_x + Ā_actᵀ r_act / δ, whose equality rows (always
  /// active) are the equality class of row_class_ in polish_stage_ (weight 1/δ, the other
  /// classes 0; Gram matrix kept) and whose active single-entry rows add a²/δ to the diagonal:
  /// a new active set costs one factorization.
  bool polish_by_stage_ = false;
  detail::StageKkt polish_stage_;
  Eigen::VectorXd polish_diag_;               ///< n, the active single-entry rows' a² / δ
  Eigen::VectorXd polish_weight_;             ///< mk, 1/δ on the factorization's active rows, else 0
  /// v ← K̂⁻¹ v for the factorization of the last polish (polish_ldl_ or polish_stage_), whose
  /// active rows are those of active_.
  void polish_solve(Eigen::VectorXd& v);
  /// polish_stage_'s equality-row Gram matrix from A_scaled_ (after its values or the row
  /// types change).
  void set_polish_rows();
  std::vector<double> polish_values_;         ///< nnz(K)
  std::vector<signed char> active_;           ///< mk: −1 lower, +1 upper, 0 inactive
  std::vector<signed char> active_prev_;      ///< mk: the guess at the previous check
  std::vector<signed char> active_tried_;     ///< mk: the set of the last early polish
  bool have_guess_ = false;                   ///< active_prev_ is from this solve
  bool have_tried_ = false;                   ///< active_tried_ is from this solve
  /// The polishing matrix depends only on which rows are active (not on their sides, ρ or the
  /// data q, l, u): polish_ldl_ holds the factor for the rows in polish_rows_ while
  /// polish_cached_, across solves, until the matrices change.
  std::vector<char> polish_rows_;             ///< mk: row active in the cached factorization
  bool polish_cached_ = false;
  /// True if active_ has the cached factorization's active rows.
  bool polish_cache_hit() const;
  Eigen::VectorXd pol_b_;                     ///< mk, b_act (0 on inactive rows)
  Eigen::VectorXd pol_sol_, pol_res_;         ///< n + mk
  Eigen::VectorXd pol_xs_, pol_ys_;           ///< n, mk: polished x̄, ȳ
  Eigen::VectorXd pol_Px_, pol_Aty_, pol_Ax_; ///< n, n, mk
  Eigen::VectorXd pol_x_, pol_y_, pol_z_;     ///< n, mk, mk (original units)
  KktResiduals pol_res_kkt_;                  ///< their residuals

  KktResiduals res_;     ///< of the last compute_residuals()
  double norm_q_ = 0.0;  ///< ‖q‖∞
};

SolveStatus AdmmSolver::setup(const Qp& qp) {
  factor_ok_ = false;
  data_updated_ = false;
  if (!begin_setup(qp, qp.n(), qp.m())) return setup_status_;
  qp_ = qp;
  rho_ = settings_.rho;
  shift_x_ = Eigen::VectorXd::Zero(n_);
  shift_y_ = Eigen::VectorXd::Zero(m_);
  build_structure();
  return end_setup(factor_ok_ ? SolveStatus::unsolved : SolveStatus::non_convex);
}

void AdmmSolver::build_structure() {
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
  const int nk = n + m;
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

  // Equilibration.
  P_scaled_ = qp_.P;
  A_scaled_ = Ak_;
  q_scaled_ = Eigen::VectorXd::Zero(n);
  l_scaled_ = Eigen::VectorXd::Zero(m);
  u_scaled_ = Eigen::VectorXd::Zero(m);
  D_ = Eigen::VectorXd::Ones(n);
  E_ = Eigen::VectorXd::Ones(m);
  D_inv_ = Eigen::VectorXd::Ones(n);
  E_inv_ = Eigen::VectorXd::Ones(m);
  col_norm_ = Eigen::VectorXd::Zero(nk);
  compute_scaling();
  scale_q();
  scale_bounds();

  // K's pattern from P and A_k (its value slots: fill_kkt_values, set_rho_vector).
  K_.build(qp_.P, Ak_);
  fill_kkt_values();
  use_stage_ = has_layout_ && layout_.nx + layout_.nu >= settings_.stage_solver_min_block && layout_.n() == n &&
               layout_.m() == m_ && stage_kkt_.analyze(layout_, P_scaled_, A_scaled_);
  if (!use_stage_) kkt_.analyze(K_.K);
  p_check_.analyze(K_.P_block);

  // Step sizes from the row types.
  row_type_.assign(static_cast<std::size_t>(m), RowType::inequality);
  for (int i = 0; i < m; ++i) row_type_[i] = classify(lk_[i], uk_[i]);
  rho_vec_.resize(m);
  rho_inv_.resize(m);
  set_rho_vector();
  row_class_.assign(static_cast<std::size_t>(m), 0);
  set_stage_rows();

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
  dy_support_ = Eigen::VectorXd::Zero(m);
  Pdx_ = Eigen::VectorXd::Zero(n);
  Adx_ = Eigen::VectorXd::Zero(m);
  Atdy_ = Eigen::VectorXd::Zero(n);
  have_solution_ = false;

  {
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
  polish_cached_ = false;
  if (settings_.polish || settings_.early_polish) {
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
    pol_sol_ = Eigen::VectorXd::Zero(nk);
    pol_res_ = Eigen::VectorXd::Zero(nk);
    pol_xs_ = Eigen::VectorXd::Zero(n);
    pol_ys_ = Eigen::VectorXd::Zero(m);
    pol_Px_ = Eigen::VectorXd::Zero(n);
    pol_Aty_ = Eigen::VectorXd::Zero(n);
    pol_Ax_ = Eigen::VectorXd::Zero(m);
    pol_x_ = Eigen::VectorXd::Zero(n);
    pol_y_ = Eigen::VectorXd::Zero(m);
    pol_z_ = Eigen::VectorXd::Zero(m);
  }
  factor();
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

void AdmmSolver::kkt_solve() {
  if (!use_stage_) {
    kkt_.solve_in_place(rhs_);
    return;
  }
  stage_kkt_.reduced_solve(rho_vec_.data(), rhs_.data());
}

void AdmmSolver::scaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, Eigen::VectorXd& Ax,
                                 Eigen::VectorXd& Aty) {
  if (use_stage_) {
    stage_kkt_.multiply(xs.data(), ys.data(), Ax.data(), Aty.data());
  } else {
    multiply_both(A_scaled_, xs, ys, Ax, Aty);
  }
}

void AdmmSolver::unscaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, const Eigen::VectorXd& xu,
                                   const Eigen::VectorXd& yu, Eigen::VectorXd& Ax, Eigen::VectorXd& Aty) {
  if (!use_stage_) {
    multiply_both(Ak_, xu, yu, Ax, Aty);
    return;
  }
  stage_kkt_.multiply(xs.data(), ys.data(), Ax.data(), Aty.data());
  Ax.array() *= E_inv_.array();
  Aty.array() *= D_inv_.array() * (1.0 / c_);
}

void AdmmSolver::compute_scaling() {
  detail::ruiz_equilibrate(qp_.P, Ak_, qp_.q, settings_.scaling_iterations, true, P_scaled_, A_scaled_, D_, E_, c_,
                           col_norm_);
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
  factor_ok_ = false;
  if (!p_check_.factor(K_.values())) return;  // leading block: same value prefix as K
  for (double d : p_check_.d()) {
    if (d < convexity_floor_) return;
  }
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
  q_valid_ = detail::all_finite(qp_.q);
  scale_q();
  data_updated_ = true;
}

void AdmmSolver::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                               const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!accepts_data()) return;
  check_bounds_size(l, u);
  qp_.l = l;
  qp_.u = u;
  data_updated_ = true;
  bounds_valid_ = true;
  bool dropped_row_bounded = false;
  for (int i = 0; i < m_; ++i) {
    const double li = qp_.l[i];
    const double ui = qp_.u[i];
    if (std::isnan(li) || std::isnan(ui) || li > ui || li >= kInfinity || ui <= -kInfinity) {
      bounds_valid_ = false;
      continue;
    }
    if (row_slot_[i] < 0 && classify(li, ui) != RowType::free_row) dropped_row_bounded = true;
  }
  if (!bounds_valid_) return;
  if (dropped_row_bounded) {
    // A row dropped at setup is now constrained: new structure (allocates), cold start.
    build_structure();
    setup_status_ = factor_ok_ ? SolveStatus::unsolved : SolveStatus::non_convex;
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
  setup_status_ = factor_ok_ ? SolveStatus::unsolved : SolveStatus::non_convex;
  return true;
}

void AdmmSolver::compute_residuals() {
  // Iterates in the original units: x = D x̄, z = E⁻¹ z̄, y = E ȳ / c.
  xu_ = D_.cwiseProduct(x_);
  zu_ = E_inv_.cwiseProduct(z_);
  yu_ = (1.0 / c_) * E_.cwiseProduct(y_);
  unscaled_products(x_, y_, xu_, yu_, Ax_, Aty_);
  symmetric_upper_multiply(qp_.P, xu_, Px_);
  res_ = detail::kkt_residuals(Ax_, zu_, Px_, qp_.q, Aty_, norm_q_);
}

double AdmmSolver::residual_ratio() const { return res_.ratio(settings_.eps_abs, settings_.eps_rel); }

bool AdmmSolver::converged(double factor) const { return res_.within(settings_.eps_abs, settings_.eps_rel, factor); }

bool AdmmSolver::primal_infeasible() {
  if (mk_ == 0) return false;
  // δy projected onto the polar of the recession cone of [l, u]: no positive part where u is
  // infinite, no negative part where l is infinite.
  polar_difference(mk_, c_, E_.data(), y_.data(), y_prev_.data(), lk_.data(), uk_.data(), dy_.data(),
                   dy_support_.data());
  const double norm_dy = max_abs(dy_.array());
  const double support = dy_support_.sum();  // uᵀ max(δy, 0) + lᵀ min(δy, 0)
  if (!(norm_dy > kDivisionFloor)) return false;
  return detail::farkas_test(Ak_, dy_, support, settings_.eps_prim_inf * norm_dy, Atdy_);
}

bool AdmmSolver::dual_infeasible() {
  dx_.array() = D_.array() * (x_.array() - x_prev_.array());
  const double norm_dx = max_abs(dx_.array());
  const double q_dx = qp_.q.dot(dx_);
  if (!(norm_dx > kDivisionFloor)) return false;
  return detail::unbounded_ray_test(qp_.P, Ak_, lk_, uk_, dx_, q_dx, settings_.eps_dual_inf * norm_dx, Pdx_, Adx_);
}

bool AdmmSolver::adapt_rho() {
  if (mk_ == 0) return false;
  // Residuals and norms of the scaled problem, where ρ acts: Ā x̄ = E A x, z̄,
  // P̄ x̄ = c D P x, Āᵀ ȳ = c D Aᵀ y, q̄ (whole-vector reductions: vectorized).
  const auto ax = E_.array() * Ax_.array();
  const auto px = (c_ * D_.array()) * Px_.array();
  const auto aty = (c_ * D_.array()) * Aty_.array();
  const double prim = max_abs(ax - z_.array());
  const double norm_Ax = max_abs(ax);
  const double norm_z = max_abs(z_.array());
  const double dual = max_abs(px + aty + q_scaled_.array());
  const double norm_Px = max_abs(px);
  const double norm_Aty = max_abs(aty);
  const double norm_q = max_abs(q_scaled_.array());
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
  ++info_admm_.rho_updates;
  return true;
}

void AdmmSolver::shifted_start() {
  // Previous result (original units, all rows) moved one stage earlier; the last input and
  // multipliers stay, the last state follows the model: q_N ← A q_N + B u_{N−1} + c.
  const SparseLayout& L = layout_;
  const int nx = L.nx, nu = L.nu, N = L.N;
  const Eigen::VectorXd& xp = result_.x;
  const Eigen::VectorXd& yp = result_.y;
  shift_x_ = xp;
  shift_y_ = yp;
  for (int k = 0; k < N; ++k) shift_x_.segment(L.state(k), nx) = xp.segment(L.state(k + 1), nx);
  for (int k = 0; k + 1 < N; ++k) shift_x_.segment(L.input(k), nu) = xp.segment(L.input(k + 1), nu);
  for (int i = 0; i < nx; ++i) {
    double v = model_.c[i];
    for (int j = 0; j < nx; ++j) v += model_.A(i, j) * xp[L.state(N) + j];
    for (int j = 0; j < nu; ++j) v += model_.B(i, j) * xp[L.input(N - 1) + j];
    shift_x_[L.state(N) + i] = v;
  }
  // Row block b (b = 0: q_0 = x̂; b = k + 1: dynamics of step k) takes block b + 1's y.
  for (int b = 0; b < N; ++b) shift_y_.segment(b * nx, nx) = yp.segment((b + 1) * nx, nx);
  for (int k = 1; k < N; ++k) {
    shift_y_.segment(L.state_bound_row(k), nx) = yp.segment(L.state_bound_row(k + 1), nx);
  }
  for (int k = 0; k + 1 < N; ++k) {
    shift_y_.segment(L.input_bound_row(k), nu) = yp.segment(L.input_bound_row(k + 1), nu);
  }
  x_ = shift_x_.cwiseProduct(D_inv_);
  for (int i = 0; i < mk_; ++i) y_[i] = c_ * shift_y_[kept_[i]] * E_inv_[i];
}

double AdmmSolver::start_residual() {
  scaled_products(x_, y_, Adx_, Atdy_);
  z_ = Adx_.cwiseMax(l_scaled_).cwiseMin(u_scaled_);
  symmetric_upper_multiply(P_scaled_, x_, Pdx_);
  const double prim = mk_ == 0 ? 0.0 : (Adx_ - z_).lpNorm<Eigen::Infinity>();
  const double dual = n_ == 0 ? 0.0 : (Pdx_ + q_scaled_ + Atdy_).lpNorm<Eigen::Infinity>();
  return std::max(prim, dual);
}

void AdmmSolver::anderson_step() {
  const int n = n_, m = mk_, mem = settings_.anderson_memory;
  aa_g_.head(n) = x_;
  aa_g_.segment(n, m) = z_;
  aa_g_.tail(m) = rho_inv_.cwiseProduct(y_);
  aa_f_ = aa_g_ - aa_s_;
  const double fnorm2 = aa_f_.squaredNorm();
  // Safeguard: a residual far above the best since the reset restarts from the plain step.
  if (fnorm2 > kAndersonRestart * aa_best_) anderson_reset();
  aa_best_ = std::min(aa_best_, fnorm2);
  if (aa_have_prev_) {
    const int c = aa_head_;
    aa_dF_.col(c) = aa_f_ - aa_f_prev_;
    aa_dG_.col(c) = aa_g_ - aa_g_prev_;
    aa_head_ = (aa_head_ + 1) % mem;
    aa_count_ = std::min(aa_count_ + 1, mem);
    // Gram entries of the new column (the others are unchanged).
    for (int k = 0; k < aa_count_; ++k) {
      const double v = aa_dF_.col(c).dot(aa_dF_.col(k));
      aa_gram_(c, k) = v;
      aa_gram_(k, c) = v;
    }
  }
  aa_f_prev_ = aa_f_;
  aa_g_prev_ = aa_g_;
  aa_have_prev_ = true;
  const int cnt = aa_count_;
  if (cnt == 0) return;
  double trace = 0.0;
  for (int k = 0; k < cnt; ++k) {
    aa_gamma_[k] = aa_dF_.col(k).dot(aa_f_);
    trace += aa_gram_(k, k);
  }
  // Normal equations (ΔFᵀΔF + λI) γ = ΔFᵀ f, λ relative to the mean diagonal, by Cholesky.
  if (!(trace > 0.0) || !std::isfinite(trace)) {
    anderson_reset();
    return;
  }
  const double lambda = kAndersonRegularization * trace / cnt;
  for (int a = 0; a < cnt; ++a) {
    for (int b = 0; b <= a; ++b) aa_chol_(a, b) = aa_gram_(a, b);
    aa_chol_(a, a) += lambda;
  }
  for (int a = 0; a < cnt; ++a) {  // L Lᵀ in the lower triangle
    for (int b = 0; b < a; ++b) {
      double v = aa_chol_(a, b);
      for (int k = 0; k < b; ++k) v -= aa_chol_(a, k) * aa_chol_(b, k);
      aa_chol_(a, b) = v / aa_chol_(b, b);
    }
    double d = aa_chol_(a, a);
    for (int k = 0; k < a; ++k) d -= aa_chol_(a, k) * aa_chol_(a, k);
    if (!(d > 0.0)) {
      anderson_reset();
      return;
    }
    aa_chol_(a, a) = std::sqrt(d);
  }
  for (int a = 0; a < cnt; ++a) {
    double v = aa_gamma_[a];
    for (int k = 0; k < a; ++k) v -= aa_chol_(a, k) * aa_gamma_[k];
    aa_gamma_[a] = v / aa_chol_(a, a);
  }
  for (int a = cnt - 1; a >= 0; --a) {
    double v = aa_gamma_[a];
    for (int k = a + 1; k < cnt; ++k) v -= aa_chol_(k, a) * aa_gamma_[k];
    aa_gamma_[a] = v / aa_chol_(a, a);
  }
  // s ← g − ΔG γ.
  for (int k = 0; k < cnt; ++k) aa_g_ -= aa_gamma_[k] * aa_dG_.col(k);
  x_ = aa_g_.head(n);
  z_ = aa_g_.segment(n, m);
  y_ = rho_vec_.cwiseProduct(aa_g_.tail(m));
}

bool AdmmSolver::guess_active_set() {
  // Distinct arrays (restrict): a store into a signed char array may alias anything, and a loop
  // over the members would reload their data pointers after each one.
  const RowType* __restrict type = row_type_.data();
  const double* __restrict y = y_.data();
  const double* __restrict z = z_.data();
  const double* __restrict l = l_scaled_.data();
  const double* __restrict u = u_scaled_.data();
  signed char* __restrict active = active_.data();
  signed char* __restrict prev = active_prev_.data();
  const int m = mk_;
  bool same = have_guess_;
  for (int i = 0; i < m; ++i) {
    signed char a = 0;
    if (type[i] == RowType::equality) {
      a = y[i] >= 0.0 ? 1 : -1;
    } else if (l[i] > -kInfinity && z[i] - l[i] < -y[i]) {
      a = -1;
    } else if (u[i] < kInfinity && u[i] - z[i] < y[i]) {
      a = 1;
    }
    active[i] = a;
    if (type[i] != RowType::equality && prev[i] != a) same = false;
    prev[i] = a;
  }
  have_guess_ = true;
  return same;
}

bool AdmmSolver::polish_cache_hit() const {
  if (!polish_cached_) return false;
  const signed char* __restrict active = active_.data();
  const char* __restrict rows = polish_rows_.data();
  const int m = mk_;
  int differs = 0;  // no early exit: the loop is vectorized
  for (int i = 0; i < m; ++i) differs |= (active[i] != 0) != (rows[i] != 0);
  return !differs;
}

bool AdmmSolver::polish(bool early) {
  // The correction rounds decide on the unrefined point (off by O(δ)); the set that needs no
  // correction is solved again with refinement, on the same (cached) factorization. An attempt
  // on the cached factorization (the active rows of an earlier solve, likely right) refines at
  // once.
  int corrections = 0;
  bool refine = !early || settings_.polish_corrections == 0 || polish_cache_hit();
  for (;;) {
    const bool strict = early && corrections < settings_.polish_corrections;
    const PolishOutcome outcome = polish_once(early, strict, refine || !strict ? settings_.polish_refine_iter : 0);
    if (outcome == PolishOutcome::accepted) return true;
    if (outcome == PolishOutcome::failed || !strict) return false;
    // One primal-dual active-set step from the rejected point: an active row whose multiplier
    // has the wrong sign leaves, an inactive row the point violates joins on its violated side.
    // (Distinct arrays, restrict: a store into active_ could alias the members' arrays.)
    bool changed = false;
    {
      const double* __restrict l = lk_.data();
      const double* __restrict u = uk_.data();
      const double* __restrict y = pol_y_.data();
      const double* __restrict ax = pol_Ax_.data();
      signed char* __restrict active = active_.data();
      const int m = mk_;
      for (int i = 0; i < m; ++i) {
        if (l[i] == u[i]) continue;
        signed char a = active[i];
        if (a < 0 && y[i] > 0.0) a = 0;
        else if (a > 0 && y[i] < 0.0) a = 0;
        else if (a == 0 && ax[i] > u[i]) a = 1;
        else if (a == 0 && ax[i] < l[i]) a = -1;
        changed = changed || a != active[i];
        active[i] = a;
      }
    }
    if (!changed) {
      if (!refine) {  // the same rows, refined
        refine = true;
        continue;
      }
      // Nothing to correct: the point stands or falls by the tolerances.
      if (outcome != PolishOutcome::inexact) return false;
      take_polished();
      return true;
    }
    refine = false;
    ++corrections;
    ++info_admm_.polish_corrections;
  }
}

void AdmmSolver::set_polish_rows() {
  polish_by_stage_ = use_stage_ && (settings_.polish || settings_.early_polish);
  for (int i = 0; polish_by_stage_ && i < mk_; ++i) {
    const int entries = stage_kkt_.row_ptr()[i + 1] - stage_kkt_.row_ptr()[i];
    if (row_type_[i] != RowType::equality && entries != 1) polish_by_stage_ = false;
  }
  polish_cached_ = false;
  // The iteration's row classes (set_stage_rows): polishing weighs the equality class only.
  if (polish_by_stage_) polish_stage_.set_rows(A_scaled_, row_class_.data());
}

void AdmmSolver::polish_solve(Eigen::VectorXd& v) {
  if (!polish_by_stage_) {
    polish_ldl_.solve_in_place(v);
    return;
  }
  // K̂ [x; y] = [r_x; r_y]: y_act = (Ā_act x − r_act) / δ, inactive rows −y_i = r_i.
  polish_stage_.reduced_solve(polish_weight_.data(), v.data());
}

AdmmSolver::PolishOutcome AdmmSolver::polish_once(bool early, bool strict, int refine_iter) {
  const int n = n_;
  const int m = mk_;
  const double delta = settings_.polish_delta;
  if (!early) {
    // Active set from ȳ.
    for (int i = 0; i < m; ++i) {
      signed char a = 0;
      if (row_type_[i] == RowType::equality) {
        a = y_[i] >= 0.0 ? 1 : -1;
      } else if (y_[i] < -delta && l_scaled_[i] > -kInfinity) {
        a = -1;
      } else if (y_[i] > delta && u_scaled_[i] < kInfinity) {
        a = 1;
      }
      active_[i] = a;
    }
  }
  {
    // (Distinct arrays, restrict: the loops over signed char and double members stay scalar.)
    const signed char* __restrict active = active_.data();
    const double* __restrict l = l_scaled_.data();
    const double* __restrict u = u_scaled_.data();
    double* __restrict b = pol_b_.data();
    for (int i = 0; i < m; ++i) b[i] = active[i] < 0 ? l[i] : (active[i] > 0 ? u[i] : 0.0);
  }
  if (polish_cache_hit()) {
    ++info_admm_.polish_reuses;
  } else {
    polish_cached_ = false;
    ++info_admm_.polish_factorizations;
    if (polish_by_stage_) {
      polish_diag_.setZero();
      {
        const signed char* __restrict active = active_.data();
        double* __restrict weight = polish_weight_.data();
        for (int i = 0; i < m; ++i) weight[i] = active[i] != 0 ? 1.0 / delta : 0.0;
      }
      for (int i = 0; i < m; ++i) {
        if (active_[i] == 0 || row_type_[i] == RowType::equality) continue;
        const int q = stage_kkt_.row_ptr()[i];
        const double a = A_scaled_.valuePtr()[stage_kkt_.row_pos()[q]];
        polish_diag_[stage_kkt_.row_col()[q]] += a * a / delta;
      }
      if (!polish_stage_.factor(P_scaled_, delta, class_weights(0.0, 1.0 / delta, 0.0), polish_diag_.data())) {
        return PolishOutcome::failed;
      }
    }
  }
  if (!polish_cached_ && !polish_by_stage_) {
    // K̂ = [P̄ + δI, Ā_actᵀ; Ā_act, −δI] on K's pattern; inactive rows: zero entries, −1 pivot.
    const double* k_values = K_.values();
    std::copy(k_values, k_values + K_.K.nonZeros(), polish_values_.begin());
    for (int j = 0; j < n; ++j) polish_values_[K_.diag[j]] += delta - settings_.sigma;
    const int* a_outer = A_scaled_.outerIndexPtr();
    const int* a_inner = A_scaled_.innerIndexPtr();
    for (int j = 0; j < n; ++j) {
      for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
        if (active_[a_inner[p]] == 0) polish_values_[K_.a_slot[p]] = 0.0;
      }
    }
    for (int i = 0; i < m; ++i) polish_values_[K_.diag[n + i]] = active_[i] != 0 ? -delta : -1.0;
    if (!polish_ldl_.factor(polish_values_.data())) return PolishOutcome::failed;
    if (polish_ldl_.positive_pivots() != n || polish_ldl_.negative_pivots() != m) return PolishOutcome::failed;
  }
  if (!polish_cached_) {
    const signed char* __restrict active = active_.data();
    char* __restrict rows = polish_rows_.data();
    for (int i = 0; i < m; ++i) rows[i] = active[i] != 0 ? 1 : 0;
    polish_cached_ = true;
  }

  // Solve, then refine against K = [P̄, Ā_actᵀ; Ā_act, 0] (inactive rows: −ȳ_i = 0):
  //   sol ← sol + K̂⁻¹ (rhs − K sol).
  pol_sol_.head(n) = -q_scaled_;
  pol_sol_.tail(m) = pol_b_;
  polish_solve(pol_sol_);
  // Refinement stops early once the residual is at rounding level (one pass usually: the
  // regularization error after the first solve is O(δ), after one refinement O(δ²)) and far
  // below the absolute tolerance (the duality gap of a polished point follows the refinement).
  const double refine_floor = std::min(kPolishRefineStop * std::max({1.0, inf_norm(q_scaled_), inf_norm(pol_b_)}),
                                       kPolishRefineTolerance * settings_.eps_abs);
  for (int it = 0; it < refine_iter; ++it) {
    pol_xs_ = pol_sol_.head(n);
    active_part(m, active_.data(), pol_sol_.data() + n, pol_ys_.data());
    symmetric_upper_multiply(P_scaled_, pol_xs_, pol_Px_);
    scaled_products(pol_xs_, pol_ys_, pol_Ax_, pol_Aty_);
    pol_res_.head(n) = -q_scaled_ - pol_Px_ - pol_Aty_;
    {
      const signed char* __restrict active = active_.data();
      const double* __restrict b = pol_b_.data();
      const double* __restrict ax = pol_Ax_.data();
      const double* __restrict sol = pol_sol_.data() + n;
      double* __restrict res = pol_res_.data() + n;
      for (int i = 0; i < m; ++i) res[i] = active[i] != 0 ? b[i] - ax[i] : sol[i];
    }
    if (inf_norm(pol_res_) <= refine_floor) break;
    polish_solve(pol_res_);
    pol_sol_ += pol_res_;
  }
  pol_xs_ = pol_sol_.head(n);
  active_part(m, active_.data(), pol_sol_.data() + n, pol_ys_.data());

  // Residuals in the original units: r_p = ‖A x − Π(A x)‖∞, r_d = ‖P x + q + Aᵀ y‖∞.
  pol_x_ = D_.cwiseProduct(pol_xs_);
  pol_y_ = (1.0 / c_) * E_.cwiseProduct(pol_ys_);
  unscaled_products(pol_xs_, pol_ys_, pol_x_, pol_y_, pol_Ax_, pol_Aty_);
  pol_z_ = pol_Ax_.cwiseMax(lk_).cwiseMin(uk_);
  symmetric_upper_multiply(qp_.P, pol_x_, pol_Px_);
  pol_res_kkt_ = detail::kkt_residuals(pol_Ax_, pol_z_, pol_Px_, qp_.q, pol_Aty_, norm_q_);
  const double prim = pol_res_kkt_.primal, dual = pol_res_kkt_.dual;
  if (!std::isfinite(prim) || !std::isfinite(dual)) return PolishOutcome::failed;
  bool exact = true;
  if (early) {
    if (prim > pol_res_kkt_.primal_tolerance(settings_.eps_abs, settings_.eps_rel) ||
        dual > pol_res_kkt_.dual_tolerance(settings_.eps_abs, settings_.eps_rel)) {
      return PolishOutcome::rejected;
    }
    exact = prim <= kPolishExact * (1.0 + std::max(pol_res_kkt_.norm_Ax, pol_res_kkt_.norm_z));
  } else if (prim > std::max(res_.primal, kPolishAcceptFloor) || dual > std::max(res_.dual, kPolishAcceptFloor)) {
    return PolishOutcome::rejected;
  }
  // y must have the sign of its active side (rows with l < u).
  // (Every row tested, no early exit, quiet comparisons: the loop is vectorized.)
  const double sign_tol = kPolishSignTolerance * std::max(1.0, inf_norm(pol_y_));
  {
    const signed char* __restrict active = active_.data();
    const double* __restrict l = lk_.data();
    const double* __restrict u = uk_.data();
    const double* __restrict y = pol_y_.data();
    int wrong = 0;
    for (int i = 0; i < m; ++i) {
      const int lower = active[i] < 0, upper = active[i] > 0;
      wrong |= ((lower & std::isgreater(y[i], sign_tol)) | (upper & std::isless(y[i], -sign_tol))) & (l[i] != u[i]);
    }
    if (wrong) return PolishOutcome::rejected;
  }
  if (strict && !exact) return PolishOutcome::inexact;
  take_polished();
  return PolishOutcome::accepted;
}

void AdmmSolver::take_polished() {
  xu_ = pol_x_;
  yu_ = pol_y_;
  zu_ = pol_z_;
  Ax_ = pol_Ax_;
  Px_ = pol_Px_;
  Aty_ = pol_Aty_;
  res_.primal = pol_res_kkt_.primal;
  res_.dual = pol_res_kkt_.dual;
  x_ = pol_xs_;
  y_ = pol_ys_;
  z_ = E_.cwiseProduct(pol_z_);
}

void AdmmSolver::record_iteration(int iteration) {
  IterationRecord r;
  r.iteration = iteration;
  r.primal_residual = res_.primal;
  r.dual_residual = res_.dual;
  r.rho = rho_;
  record(r);
}

void AdmmSolver::finish(SolveStatus status, int iterations) {
  result_.x = xu_;
  result_.y.setZero();
  for (int i = 0; i < mk_; ++i) result_.y[kept_[i]] = yu_[i];
  result_.objective = qp_.objective(xu_);
  result_.primal_residual = res_.primal;
  result_.dual_residual = res_.dual;
  clear_certificates();
  if (status == SolveStatus::primal_infeasible) {
    const double s = 1.0 / dy_.lpNorm<Eigen::Infinity>();
    for (int i = 0; i < mk_; ++i) result_.primal_infeasibility_certificate[kept_[i]] = s * dy_[i];
  }
  if (status == SolveStatus::dual_infeasible) {
    result_.dual_infeasibility_certificate = dx_ / dx_.lpNorm<Eigen::Infinity>();
  }
  end_solve(status, iterations);
}

const QpResult& AdmmSolver::solve() {
  info_admm_ = AdmmInfo{};
  info_admm_.kept_rows = mk_;
  const bool updated = data_updated_;
  data_updated_ = false;
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);
  if (!factor_ok_) return end_early(SolveStatus::non_convex);

  // Starting point: an explicit warm start, else the previous solution (or, for a new MPC step,
  // that solution shifted one stage, if it starts with a smaller residual), else zero;
  // z = Π(A x).
  const bool warm = warm_pending_ || (settings_.warm_start && have_solution_);
  if (warm_pending_) {
    x_ = warm_x_.cwiseProduct(D_inv_);
    for (int i = 0; i < mk_; ++i) y_[i] = c_ * warm_y_[kept_[i]] * E_inv_[i];
    warm_pending_ = false;
    start_residual();
  } else if (warm) {
    const double r_plain = start_residual();
    if (updated && settings_.shift_warm_start && has_layout_ && layout_.n() == n_ && layout_.m() == m_ &&
        layout_.N >= 1) {
      // The shifted plan fits a reference moving in absolute time; the plan as it is fits a
      // loop at rest (its shape follows the time to go). Take the one that starts closer.
      x_prev_ = x_;
      y_prev_ = y_;
      z_prev_ = z_;
      shifted_start();
      if (start_residual() < r_plain) {
        info_admm_.shifted_start = true;
      } else {
        x_.swap(x_prev_);
        y_.swap(y_prev_);
        z_.swap(z_prev_);
      }
    }
  }
  if (!warm) {
    x_.setZero();
    z_.setZero();
    y_.setZero();
  }

  const int n = n_;
  const int m = mk_;
  const double sigma = settings_.sigma;
  const double alpha = settings_.alpha;
  const int max_iter = settings_.max_iter;
  const int check_interval = settings_.check_interval;
  const int rho_interval = settings_.adaptive_rho_interval;
  const double* q = q_scaled_.data();
  const double* l = l_scaled_.data();
  const double* u = u_scaled_.data();
  double* x = x_.data();
  double* z = z_.data();
  double* y = y_.data();
  double* rhs = rhs_.data();

  SolveStatus status = SolveStatus::unsolved;
  bool residuals_current = false;
  int early_attempts = 0;
  bool anderson = settings_.anderson_memory > 0 && m + n > 0;
  // Solves that end within their first checks (a warm start near the answer) run plain ADMM:
  // the acceleration and the final polishing attempt start with a longer solve.
  const int long_solve = kLongSolveChecks * check_interval;
  if (anderson) anderson_reset();
  aa_mile_ratio_ = kInfinity;
  aa_mile_iter_ = 0;
  if (anderson) {
    x_start_ = x_;
    z_start_ = z_;
    y_start_ = y_;
  }
  have_guess_ = false;
  have_tried_ = false;
  int iter = 0;
  while (iter < max_iter) {
    ++iter;
    const double* rho = rho_vec_.data();
    const double* rho_inv = rho_inv_.data();
    // A warm start is often already converged: its first iteration is checked too.
    const bool check = iter % check_interval == 0 || iter == max_iter || (warm && iter == 1);
    const bool adapt = settings_.adaptive_rho && iter % rho_interval == 0;
    // Previous iterates are needed only by the infeasibility tests at a check.
    if (check) {
      x_prev_ = x_;
      y_prev_ = y_;
    }

    if (anderson) {  // the state the step starts from, s = (x̄, z̄, R⁻¹ȳ)
      aa_s_.head(n) = x_;
      aa_s_.segment(n, m) = z_;
      aa_s_.tail(m) = rho_inv_.cwiseProduct(y_);
    }
    // Right-hand side [σ xₖ − q; zₖ − R⁻¹ yₖ], then [x̃; ν] = K⁻¹ rhs.
    for (int j = 0; j < n; ++j) rhs[j] = sigma * x[j] - q[j];
    for (int i = 0; i < m; ++i) rhs[n + i] = z[i] - rho_inv[i] * y[i];
    kkt_solve();

    for (int j = 0; j < n; ++j) x[j] = alpha * rhs[j] + (1.0 - alpha) * x[j];
    update_zy(m, alpha, rhs + n, rho, rho_inv, l, u, z, y);
    residuals_current = false;

    if (check || adapt || recording()) {
      compute_residuals();
      residuals_current = true;
    }
    if (recording()) record_iteration(iter);
    if (check) {
      if (converged()) {
        status = SolveStatus::solved;
        break;
      }
      // Early polishing: in a long solve once the residuals are near the tolerances and the
      // guessed active set repeats; in a short one (a warm start) whenever the guess has the
      // active rows of the cached polishing factorization, which makes the attempt one solve
      // with refinement (a loop whose active set holds is solved exactly at its first check).
      bool attempt = false;
      if (settings_.early_polish && early_attempts < settings_.early_polish_max) {
        if (iter >= long_solve) {
          attempt = converged(settings_.early_polish_factor) && guess_active_set();
        } else {
          // A warm start's first check: its guessed set (often the last step's with a few rows
          // changed) is tried with corrections even if that needs a factorization.
          const bool first = settings_.warm_polish && warm && iter == 1;
          if (first || polish_cached_) {
            guess_active_set();
            attempt = first || polish_cache_hit();
          }
        }
        attempt = attempt && !(have_tried_ && active_ == active_tried_);
      }
      if (attempt) {
        ++early_attempts;
        active_tried_ = active_;
        have_tried_ = true;
        info_admm_.polish_attempted = true;
        if (polish(true)) {
          info_admm_.polished = true;
          mark("polished");
          status = SolveStatus::solved;
          break;
        }
        mark("polish");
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
    if (time_limit_reached(settings_.time_limit)) {
      status = SolveStatus::time_limit;
      break;
    }
    if (anderson && check && iter - aa_mile_iter_ >= kAndersonStallIterations) {
      // Progress test: the residuals over their tolerances must shrink by kAndersonProgress
      // within kAndersonStallIterations, else the solve restarts as plain ADMM (on an
      // infeasible problem they stall, and the infeasibility tests need plain iterates).
      const double r = residual_ratio();
      if (r > kAndersonProgress * aa_mile_ratio_) {
        anderson = false;
        mark("restart");
        x_ = x_start_;  // plain ADMM from the start: its path, its infeasibility detection
        z_ = z_start_;
        y_ = y_start_;
      } else {
        aa_mile_ratio_ = r;
        aa_mile_iter_ = iter;
      }
    }
    // A new ρ changes the map: the acceleration starts a new history from the plain iterate.
    if (adapt && iter < max_iter && adapt_rho()) {
      mark("rho");
      if (anderson) anderson_reset();
    } else if (anderson && iter >= long_solve) {
      anderson_step();
    }
  }
  if (status == SolveStatus::unsolved) status = SolveStatus::max_iterations;
  if (!residuals_current) compute_residuals();
  if ((status == SolveStatus::max_iterations || status == SolveStatus::time_limit) && converged(kInaccurateFactor)) {
    status = SolveStatus::solved_inaccurate;
  }
  if (settings_.early_polish && !info_admm_.polished && (iter > long_solve || polish_cached_) &&
      (status == SolveStatus::solved || status == SolveStatus::solved_inaccurate)) {
    // The converged iterate's active set, unless it was just tried: an exact KKT point on it
    // that meets the tolerances replaces the ADMM point (its objective is exact). A short
    // solve tries it only when the cached factorization fits (no factorization to pay).
    guess_active_set();
    if ((iter > long_solve || polish_cache_hit()) && !(have_tried_ && active_ == active_tried_)) {
      info_admm_.polish_attempted = true;
      if (polish(true)) {
        info_admm_.polished = true;
        status = SolveStatus::solved;
      }
      mark(info_admm_.polished ? "polished" : "polish");
    }
  }
  if (settings_.polish && !info_admm_.polished && (status == SolveStatus::solved || status == SolveStatus::solved_inaccurate)) {
    info_admm_.polish_attempted = true;
    info_admm_.polished = polish();
    if (info_admm_.polished) status = SolveStatus::solved;
    mark(info_admm_.polished ? "polished" : "polish");
  }
  info_admm_.rho = rho_;
  info_admm_.stage_solver = use_stage_;
  info_admm_.polish_stage = polish_by_stage_;
  finish(status, iter);
  return result_;
}

}  // namespace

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
  return std::make_unique<AdmmSolver>(settings, nullptr);
}

std::unique_ptr<QpSolver> make_admm_solver(const MpcProblem& problem, const AdmmSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  return std::make_unique<AdmmSolver>(settings, &problem);
}

}  // namespace mpc
