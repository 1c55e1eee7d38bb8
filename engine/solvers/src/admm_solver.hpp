#pragma once
// The ADMM solver (mpc/solvers/admm.hpp), shared by its sources:
//   admm_setup.cpp      setup: kept rows, equilibration, the KKT matrix and its factorization;
//                       the updates; the settings
//   admm_iteration.cpp  the ADMM iteration, its termination and infeasibility tests, ρ
//                       adaptation, the starting points (shifted warm start)
//   admm_polish.cpp     polishing on a guessed active set, early polishing, active-set corrections
//   admm_anderson.cpp   Anderson acceleration
// Each file's comment describes its part of the method. Internal to the solvers room.
#include <array>
#include <vector>

#include "mpc/linalg/ldl.hpp"
#include "mpc/qp/mpc_problem.hpp"
#include "mpc/solvers/admm.hpp"
#include "solver_base.hpp"
#include "sparse_kkt.hpp"
#include "stage_kkt.hpp"

namespace mpc::detail::admm {

constexpr double kRhoMin = 1e-6;  ///< ρ bounds; rows free on both sides use kRhoMin
constexpr double kRhoMax = 1e6;
constexpr double kRhoEqualityFactor = 1e3;   ///< ρ_i = 1e3 ρ on equality rows
constexpr double kEqualityTolerance = 1e-4;  ///< a row with u_i − l_i ≤ this is an equality
constexpr double kDivisionFloor = 1e-30;     ///< guards the norm ratios of the ρ estimate
/// P + σI counts as positive semidefinite if its smallest LDLᵀ pivot is ≥ −this · max(1, max |P_jj|).
constexpr double kConvexityTolerance = 1e-9;
constexpr double kInaccurateFactor = 10.0;         ///< solved_inaccurate: residuals within this × tolerance
constexpr int kLongSolveChecks = 2;                ///< acceleration and final polish after this many checks
constexpr int kAndersonStallIterations = 50;       ///< residual progress is tested over this many iterations
constexpr double kAndersonProgress = 0.8;          ///< ... and must shrink by this factor
constexpr double kAndersonRestart = 1e4;           ///< restart when ‖f‖² exceeds this × its best
constexpr double kAndersonRegularization = 1e-10;  ///< λ of the normal equations, × mean ‖Δf‖²
constexpr double kPolishAcceptFloor = 1e-10;       ///< polished residuals below this are always good enough
constexpr double kPolishRefineStop = 1e-10;        ///< polishing refinement: residual at rounding level, relative
constexpr double kPolishRefineTolerance = 1e-6;    ///< ... and at most this × eps_abs
constexpr double kPolishExact = 1e-9;              ///< an exact polished point: primal residual, relative
constexpr double kPolishSignTolerance = 1e-9;      ///< wrong-sign y allowed, relative to max(1, ‖y‖∞)

/// The stage solver's row classes (row_class_; StageKkt weighs each class by one factor).
enum RowClass : int { kClassInequality = 0, kClassEquality = 1, kClassFree = 2 };
static_assert(StageKkt::kClasses == 3, "one StageKkt class per RowClass");

/// StageKkt's weight of each row class.
inline std::array<double, StageKkt::kClasses> class_weights(double inequality, double equality, double free_rows) {
  std::array<double, StageKkt::kClasses> w{};
  w[kClassInequality] = inequality;
  w[kClassEquality] = equality;
  w[kClassFree] = free_rows;
  return w;
}

/// ‖v‖∞, 0 for an empty v.
inline double inf_norm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

class AdmmSolver final : public SolverBase {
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
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  const QpResult& solve() override;

 private:
  /// Kept rows (not free on both sides) of qp_, A_k, equilibration, KKT pattern, analyses and
  /// workspace. Allocates: called by setup() and when a free row gets a finite bound.
  void build_structure();
  // Its steps (each allocates):
  /// kept_, row_slot_, mk_ and A_k = the kept rows of A (a_to_ak_), lk_, uk_ sized.
  void keep_rows();
  /// The equilibration's storage, then P̄, Ā, q̄, [l̄, ū] from the data.
  void equilibrate();
  /// K's pattern and values, and the symbolic analyses of the iteration's KKT solve.
  void analyze_kkt();
  /// row_type_ from the kept bounds, ρ_i and the stage solver's row classes.
  void classify_rows();
  /// The iterates and the workspace of one iteration and its checks.
  void allocate_iterates();
  /// The workspace of Anderson acceleration (empty when off).
  void allocate_anderson();
  /// The polishing factorizations' analyses and workspace (when early or final polishing is on).
  void allocate_polish();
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
  /// Convexity check of P + σI and LDLᵀ of K (or the stage factorization); sets convex_ and
  /// factor_ok_. No allocation.
  void factor();
  /// The status the last factor() leaves a setup or solve with: unsolved when K is factored,
  /// non_convex when P + σI is not positive semidefinite, invalid_input when P passed but K
  /// could not be factored (for a convex P it is quasi-definite, so only data beyond what double
  /// precision can factor get there).
  SolveStatus factor_status() const {
    if (factor_ok_) return SolveStatus::unsolved;
    return convex_ ? SolveStatus::invalid_input : SolveStatus::non_convex;
  }
  /// rhs_ ← K⁻¹ rhs_: the sparse LDLᵀ, or with the stage solver the reduced system
  /// (P̄ + σI + Āᵀ R Ā) x̃ = r_x + Āᵀ R r_z, ν = R (Ā x̃ − r_z). No allocation.
  void kkt_solve();
  /// Row classes of the stage solver from row_type_ and its Gram matrices. No allocation.
  void set_stage_rows();
  /// Ā x̄ and Āᵀ ȳ (scaled units): the stage blocks' dense products on the stage path, else
  /// A_scaled_'s entries.
  void scaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, Eigen::VectorXd& Ax, Eigen::VectorXd& Aty);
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
  /// The infeasibility tests of the file comment on the last iterations' differences.
  bool primal_infeasible();
  bool dual_infeasible();
  /// OSQP's ρ estimate; refactors if it moved by more than the tolerance. True if it did.
  bool adapt_rho();
  /// x̄, ȳ from the previous result moved one stage earlier (admm_iteration.cpp).
  void shifted_start();
  /// z̄ = Π(Ā x̄) for the current x̄, and max(‖Ā x̄ − z̄‖∞, ‖P̄ x̄ + q̄ + Āᵀ ȳ‖∞), the scaled
  /// residual a start point begins with. No allocation.
  double start_residual();
  /// The polishing step of admm_polish.cpp; true if the polished point was taken.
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

  // The steps of solve() (admm_iteration.cpp).
  /// One solve's iteration loop.
  struct Loop {
    bool warm = false;                           ///< started from a previous or given point
    int iter = 0;                                ///< iterations done
    int long_solve = 0;                          ///< from this iteration on: acceleration, long-solve polishing
    int early_attempts = 0;                      ///< early polishing attempts
    bool anderson = false;                       ///< accelerating (until the progress test gives it up)
    bool residuals_current = false;              ///< compute_residuals() ran on the current iterate
    SolveStatus status = SolveStatus::unsolved;  ///< set by the check that stops the loop
  };
  /// The starting point: an explicit warm start, the previous solution (after new data with the
  /// MPC layout, that solution shifted one stage if it starts closer), else zero. True if warm.
  bool choose_start(bool data_updated);
  /// The iterations until a check stops them or the iteration limit.
  void iterate(Loop& loop);
  /// One ADMM iteration: the KKT solve and the relaxed x, z, y updates (saving the start for
  /// Anderson acceleration when `anderson`). No allocation.
  void admm_step(bool anderson);
  /// The checks of a check iteration: termination, early polishing, infeasibility. True to stop.
  bool check_iterate(Loop& loop);
  /// Whether this check tries early polishing (active_ guessed when it may).
  bool early_polish_due(const Loop& loop);
  /// Anderson's progress test: gives the acceleration up, restarting plain, when it stalls.
  void anderson_progress(Loop& loop);
  /// After the loop: the status at a limit and the final polishing attempts.
  void conclude(Loop& loop);

  // The steps of polish_once() (admm_polish.cpp).
  /// active_ from ȳ (final polishing): lower-active ȳ_i < −δ, upper-active ȳ_i > δ, equality
  /// rows always.
  void guess_active_set_from_y();
  /// pol_b_: the active rows' bounds (scaled), 0 on inactive rows.
  void set_polish_rhs();
  /// The polishing matrix factored on active_'s rows: the cached factorization if it fits, else
  /// a new one (stage structure or sparse LDLᵀ). False if it fails.
  bool factor_polish();
  bool factor_polish_stage();
  bool factor_polish_ldl();
  /// pol_xs_, pol_ys_: the polishing system solved on active_ with refine_iter refinement steps.
  void solve_polish(int refine_iter);
  /// The polished point's residuals and polish_once()'s verdict on it (taking it if accepted).
  PolishOutcome judge_polished(bool early, bool strict);
  /// One primal-dual active-set step from the rejected point: an active row whose multiplier has
  /// the wrong sign leaves, an inactive row the point violates joins on its violated side. True
  /// if active_ changed.
  bool correct_active_set();

  AdmmSettings settings_;
  AdmmInfo& info_admm_ = std::get<AdmmInfo>(info_);
  SparseLayout layout_;
  LinearModel model_;  ///< the MPC model q_{k+1} = A q_k + B u_k + c (with the layout)
  bool has_layout_ = false;
  Qp qp_;
  int mk_ = 0;  ///< kept rows

  // Kept rows.
  std::vector<int> kept_;      ///< mk: row of A of kept row i
  std::vector<int> row_slot_;  ///< m: kept index of a row of A, −1 if dropped
  std::vector<int> a_to_ak_;   ///< nnz(A): value index in A_k, −1 if the row is dropped
  SparseMatrix Ak_;            ///< mk x n, kept rows of A (original units)
  Eigen::VectorXd lk_, uk_;    ///< mk, their bounds

  // KKT matrix K = [P + σI, Aᵀ; A, −R⁻¹] on the kept rows, (n + mk) x (n + mk), and where its
  // values come from (K_.p_slot: nnz(P), a diagonal entry gets + σ; K_.a_slot: nnz(A_k);
  // K_.diag[n + i]: −1/ρ_i).
  KktMatrix K_;
  SparseMatrix P_scaled_;                           ///< n x n, P̄ = c D P D (upper, pattern of P)
  SparseMatrix A_scaled_;                           ///< mk x n, Ā = E A_k D (pattern of A_k)
  Eigen::VectorXd q_scaled_, l_scaled_, u_scaled_;  ///< n, mk, mk
  Eigen::VectorXd D_;                               ///< n, variable scaling
  Eigen::VectorXd E_;                               ///< mk, constraint scaling
  Eigen::VectorXd D_inv_, E_inv_;                   ///< n, mk
  double c_ = 1.0;                                  ///< cost scaling
  Eigen::VectorXd col_norm_;                        ///< n + mk, equilibration workspace
  SparseLdl kkt_;
  SparseLdl p_check_;
  StageKkt stage_kkt_;  ///< the KKT solve over the MPC stages (use_stage_)
  bool use_stage_ = false;
  std::vector<int> row_class_;  ///< mk: the stage solver's ρ class of each row
  bool factor_ok_ = false;
  bool convex_ = false;           ///< the last factor()'s P + σI passed the convexity check
  double convexity_floor_ = 0.0;  ///< −kConvexityTolerance · max(1, max |P_jj|)

  // Step sizes.
  double rho_ = 0.1;
  std::vector<RowType> row_type_;  ///< mk
  Eigen::VectorXd rho_vec_;        ///< mk, ρ_i
  Eigen::VectorXd rho_inv_;        ///< mk, 1/ρ_i

  bool data_updated_ = false;  ///< update_q / update_bounds since the last solve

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
  void anderson_reset() {
    aa_count_ = 0;
    aa_head_ = 0;
    aa_have_prev_ = false;
    aa_best_ = kInfinity;
  }
  /// After a plain step from aa_s_: s ← g − ΔG γ with γ = argmin ‖f − ΔF γ‖₂, f = g − s. No allocation.
  void anderson_step();
  /// Appends the step's differences Δf, Δg to the history and ΔFᵀΔF's new entries.
  void anderson_push();
  /// aa_gamma_ ← γ from the regularized normal equations (ΔFᵀΔF + λI) γ = ΔFᵀ f; false (history
  /// reset) if they are not positive definite.
  bool anderson_solve();
  int aa_dim_ = 0;
  Eigen::VectorXd aa_s_, aa_g_, aa_f_, aa_g_prev_, aa_f_prev_;  ///< aa_dim_ = n + 2 mk
  Eigen::MatrixXd aa_dF_, aa_dG_;                               ///< aa_dim_ x memory, ring buffers of differences
  Eigen::MatrixXd aa_gram_;                                     ///< memory x memory, ΔFᵀΔF
  Eigen::MatrixXd aa_chol_;                                     ///< memory x memory, its regularised Cholesky factor
  Eigen::VectorXd aa_gamma_;                                    ///< memory
  int aa_count_ = 0, aa_head_ = 0;
  bool aa_have_prev_ = false;
  double aa_best_ = 0.0;                         ///< smallest ‖f‖² since the last reset
  double aa_mile_ratio_ = 0.0;                   ///< residual_ratio() at the last progress test
  int aa_mile_iter_ = 0;                         ///< iteration of the last progress test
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
  StageKkt polish_stage_;
  Eigen::VectorXd polish_diag_;    ///< n, the active single-entry rows' a² / δ
  Eigen::VectorXd polish_weight_;  ///< mk, 1/δ on the factorization's active rows, else 0
  /// v ← K̂⁻¹ v for the factorization of the last polish (polish_ldl_ or polish_stage_), whose
  /// active rows are those of active_.
  void polish_solve(Eigen::VectorXd& v);
  /// polish_stage_'s equality-row Gram matrix from A_scaled_ (after its values or the row
  /// types change).
  void set_polish_rows();
  std::vector<double> polish_values_;      ///< nnz(K)
  std::vector<signed char> active_;        ///< mk: −1 lower, +1 upper, 0 inactive
  std::vector<signed char> active_prev_;   ///< mk: the guess at the previous check
  std::vector<signed char> active_tried_;  ///< mk: the set of the last early polish
  bool have_guess_ = false;                ///< active_prev_ is from this solve
  bool have_tried_ = false;                ///< active_tried_ is from this solve
  /// The polishing matrix depends only on which rows are active (not on their sides, ρ or the
  /// data q, l, u): polish_ldl_ holds the factor for the rows in polish_rows_ while
  /// polish_cached_, across solves, until the matrices change.
  std::vector<char> polish_rows_;  ///< mk: row active in the cached factorization
  bool polish_cached_ = false;
  /// True if active_ has the cached factorization's active rows.
  bool polish_cache_hit() const;
  Eigen::VectorXd pol_b_;                      ///< mk, b_act (0 on inactive rows)
  Eigen::VectorXd pol_sol_, pol_res_;          ///< n + mk
  Eigen::VectorXd pol_xs_, pol_ys_;            ///< n, mk: polished x̄, ȳ
  Eigen::VectorXd pol_Px_, pol_Aty_, pol_Ax_;  ///< n, n, mk
  Eigen::VectorXd pol_x_, pol_y_, pol_z_;      ///< n, mk, mk (original units)
  KktResiduals pol_res_kkt_;                   ///< their residuals

  KktResiduals res_;     ///< of the last compute_residuals()
  double norm_q_ = 0.0;  ///< ‖q‖∞
};

}  // namespace mpc::detail::admm
