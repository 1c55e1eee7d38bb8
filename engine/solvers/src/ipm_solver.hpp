#pragma once
// The interior-point solver (mpc/solvers/ipm.hpp), shared by its sources:
//   ipm_setup.cpp      setup: rows, equilibration, the KKT pattern, the convexity check; the
//                      updates; the settings
//   ipm_iteration.cpp  the method (see there): KKT solves, Newton directions, the
//                      predictor-corrector iteration, termination, infeasibility, starting points
//   ipm_polish.cpp     polishing on the guessed active set
// Internal to the solvers room.
#include <vector>

#include "mpc/linalg/ldl.hpp"
#include "mpc/solvers/ipm.hpp"
#include "solver_base.hpp"
#include "sparse_kkt.hpp"

namespace mpc::detail::ipm {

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

class IpmSolver final : public SolverBase {
 public:
  explicit IpmSolver(const IpmSettings& settings) : SolverBase(IpmInfo{}, settings.max_iter + 1), settings_(settings) {}

  const char* name() const override { return "ipm"; }
  SolveStatus setup(const Qp& qp) override;
  void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) override;
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  const QpResult& solve() override;

 private:
  /// Row types and finite sides from qp_.l, qp_.u (a row whose bounds are not usable counts as
  /// free: the next solve refuses them).
  void classify_rows();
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
  /// The polishing step of ipm_polish.cpp on the current iterate. Returns true if the
  /// polished point was taken (x_, y_ replaced): when it passes the termination test, or, unless
  /// `require_pass`, when it lowers termination_measure(). The factorization of K is
  /// overwritten either way. No allocation.
  bool polish(bool require_pass);
  /// Its steps: K_polish_ (the reduced KKT matrix without regularization) and polish_rhs_ on the
  /// active set guessed from the iterate; its factorization with δ_p (grown × 100 while it
  /// fails), false if none succeeds; the refinement from the iterate, then from zero, keeping
  /// the point with the best termination_measure() in polish_best_ (true if it passes the test).
  void assemble_polish();
  bool factor_polish();
  bool refine_polished(double before, bool& have_best);
  /// The iteration record of the last evaluate_termination() after steps α_p, α_d (when recording).
  void record_iteration(int iteration, double alpha_p, double alpha_d);
  void finish(SolveStatus status, int iterations);

  // The steps of solve() (ipm_iteration.cpp).
  /// One solve's iteration loop.
  struct Loop {
    int iter = 0;
    double alpha_p = IterationRecord::kNone, alpha_d = IterationRecord::kNone;  ///< of the last step
    double best_measure = 0.0;                   ///< the best termination_measure() (10 % steps) ...
    int best_iter = 0;                           ///< ... and its iteration (the polishing stall trigger)
    int polish_attempts = 0;                     ///< stall polishing attempts
    double prev_prim = 0.0, prev_dual = 0.0;     ///< the last iterate's residuals (proximal updates)
    SolveStatus status = SolveStatus::unsolved;  ///< set by the test that stops the loop
  };
  /// The starting point (warm_start()'s pair, the previous solution or the cold start) and its
  /// proximal centres, μ and residuals.
  void start(Loop& loop);
  /// The tests before a step: termination, stall polishing, infeasibility, the limits (with the
  /// final polishing). True to stop.
  bool stop_before_step(Loop& loop);
  /// The Newton system factored, with ρ, δ × 100 after a failed factorization. False if it fails.
  bool factor_with_retries();
  /// The Mehrotra predictor-corrector direction and its step lengths (α_p, α_d in loop).
  void predictor_corrector(Loop& loop);
  /// The step (α_p, α_d), then μ and the residuals of the new iterate.
  void take_step(const Loop& loop);
  /// The proximal centres and weights ρ, δ after a step from residuals (prev_prim, prev_dual)
  /// with the previous μ.
  void update_proximal(Loop& loop, double mu_prev);

  IpmSettings settings_;
  IpmInfo& info_ipm_ = std::get<IpmInfo>(info_);
  Qp qp_;

  // KKT matrix K = [P̄ + ρI, Āᵀ; Ā, −W], (n + m) x (n + m); its diagonal from pdiag_, ρ and W.
  KktMatrix K_;
  Eigen::VectorXd pdiag_;  ///< n, P̄_jj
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
  std::vector<RowType> row_type_;    ///< m
  std::vector<char> has_l_, has_u_;  ///< m, finite lower / upper side of an inequality row
  int n_sides_ = 0;

  // Iterates (scaled) and proximal centres.
  Eigen::VectorXd x_, y_, zl_, zu_, sl_, su_;  ///< n, m, m, m, m, m
  Eigen::VectorXd xi_, lam_, nul_, nuu_;       ///< n, m, m, m
  double rho_ = 0.0, delta_ = 0.0, mu_ = 0.0, reg_floor_ = 0.0;
  int no_primal_update_ = 0, no_dual_update_ = 0;

  // Directions and workspace.
  Eigen::VectorXd dx_, dy_, dzl_, dzu_, dsl_, dsu_;  ///< n, m, m, m, m, m
  Eigen::VectorXd corr_l_, corr_u_;                  ///< m: predictor ds∘dz per side
  Eigen::VectorXd wl_, wu_, W_;                      ///< m
  Eigen::VectorXd F1_, F2_, F3_, F4_;                ///< n, m, m, m
  Eigen::VectorXd gl_, gu_;                          ///< m
  Eigen::VectorXd rhs_, sol_, kres_, kd_;            ///< n + m
  Eigen::VectorXd Ax_, Px_, Aty_, rd_;               ///< m, n, n, n (scaled)
  double prim_nr_ = 0.0, dual_nr_ = 0.0;

  // Original units.
  Eigen::VectorXd xu_, yu_, Axu_, Pxu_, Atyu_;                      ///< n, m, m, n, n
  Eigen::VectorXd cert_y_, cert_x_, cert_Ax_, cert_Px_, cert_Aty_;  ///< m, n, m, n, n
  KktResiduals res_;                                                ///< of the last evaluate_termination()
  double gap_ = 0.0;                                                ///< its duality gap

  // Polishing workspace (pattern of K).
  SparseMatrix K_polish_;                                  ///< reduced KKT matrix without δ_p, for refinement
  std::vector<double> polish_values_;                      ///< nnz(K): the factored values (with δ_p)
  Eigen::VectorXd polish_rhs_, polish_sol_, polish_best_;  ///< n + m
  Eigen::VectorXd keep_x_, keep_y_;                        ///< n, m: the iterate before polishing
};

}  // namespace mpc::detail::ipm
