#pragma once
// The Riccati interior-point solver (mpc/solvers/riccati.hpp), a class template over the stage
// shapes (compile-time 4/1 and 8/3, stack-sized up to kMaxStageSize, heap-sized beyond), shared
// by its sources, each of which instantiates the members it defines for every shape:
//   riccati_setup.cpp      stage blocks from P and A, convexity, bounds, updates, settings
//   riccati_iteration.cpp  the method (see there): residuals, the predictor-corrector iteration,
//                          termination and infeasibility, starting points
//   riccati_factor.cpp     the Riccati recursions (square-root and classic) and their LQ solves
//   riccati_polish.cpp     polishing on the guessed active set
// Internal to the solvers room.
#include <vector>

#include "mpc/linalg/dense_mv.hpp"
#include "mpc/solvers/riccati.hpp"
#include "solver_base.hpp"

namespace mpc::detail::riccati {

using Idx = Eigen::Index;

constexpr double kUnitTolerance = 1e-12;        ///< identity entries of A must be 1 within this
constexpr double kEqualityRowTolerance = 1e-9;  ///< |l − u| ≤ this · max(1, |l|) on equality rows
/// A weight block W counts as positive semidefinite if W + kConvexityTolerance · max(1, max |W_ii|) I
/// has a Cholesky factor.
constexpr double kConvexityTolerance = 1e-9;
constexpr double kColdSlackFloor = 1.0;   ///< smallest cold-start slack
constexpr double kDivergence = 1e30;      ///< iterates beyond this are a breakdown
constexpr double kMinBoundaryGap = 1e-5;  ///< 1 − the largest fraction to the boundary
constexpr int kMaxStageSize = 16;         ///< nx, nu up to this use stack-sized blocks
/// Polishing: penalty ρ_p = this · max(1, max diag H) on the guessed components, augmented-
/// Lagrangian sweeps per attempt (one suffices: the iterate's multipliers start it close and
/// the held components' multipliers are then recomputed exactly; more only cost time),
/// attempts per solve (each costs about one iteration, and one more per guess correction).
constexpr double kPolishPenalty = 1e8;
constexpr int kPolishSweeps = 1;
constexpr int kPolishMaxAttempts = 4;
/// Guess corrections per polishing attempt (wrong-signed held sides released, violated free
/// sides held, then solved again).
constexpr int kPolishCorrections = 2;
constexpr double kPolishNearMu = 100.0;  ///< polish once μ < this · eps_abs

/// Solver for stage blocks of NX states and NU inputs, each a compile-time size or
/// Eigen::Dynamic with at most MaxX / MaxU (Eigen::Dynamic: any size).
template <int NX, int NU, int MaxX, int MaxU>
class RiccatiSolver final : public SolverBase {
 public:
  using MatXX = Eigen::Matrix<double, NX, NX, Eigen::ColMajor, MaxX, MaxX>;
  using MatXU = Eigen::Matrix<double, NX, NU, Eigen::ColMajor, MaxX, MaxU>;
  using MatUX = Eigen::Matrix<double, NU, NX, (NU == 1 && NX != 1) ? Eigen::RowMajor : Eigen::ColMajor, MaxU, MaxX>;
  using MatUU = Eigen::Matrix<double, NU, NU, Eigen::ColMajor, MaxU, MaxU>;
  using VecX = Eigen::Matrix<double, NX, 1, Eigen::ColMajor, MaxX, 1>;
  using VecU = Eigen::Matrix<double, NU, 1, Eigen::ColMajor, MaxU, 1>;
  /// Stage variable w = [u; q] (nw = nu + nx).
  static constexpr int NW = (NX == Eigen::Dynamic || NU == Eigen::Dynamic) ? Eigen::Dynamic : NX + NU;
  static constexpr int MaxW = (MaxX == Eigen::Dynamic || MaxU == Eigen::Dynamic) ? Eigen::Dynamic : MaxX + MaxU;
  using MatWW = Eigen::Matrix<double, NW, NW, Eigen::ColMajor, MaxW, MaxW>;
  using MatWX = Eigen::Matrix<double, NW, NX, Eigen::ColMajor, MaxW, MaxX>;
  using VecW = Eigen::Matrix<double, NW, 1, Eigen::ColMajor, MaxW, 1>;
  /// Bounded sizes: coefficient-based products beat the blocked GEMM/GEMV kernels.
  static constexpr bool kBounded = MaxX != Eigen::Dynamic && MaxU != Eigen::Dynamic;
  /// Compile-time stage shapes (the shipped robots): Eigen's unrolled fixed-size products;
  /// every other shape uses the small dense kernels of dense_mv.hpp.
  static constexpr bool kFixed = NX != Eigen::Dynamic && NU != Eigen::Dynamic;

  RiccatiSolver(const SparseLayout& layout, const RiccatiSettings& settings);

  const char* name() const override { return "riccati"; }
  SolveStatus setup(const Qp& qp) override;
  void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) override;
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  const QpResult& solve() override;

 private:
  /// Per-stage data and factorization, k = 0..N (A, B, R, K, H unused at k = N).
  struct Stage {
    MatXX A;              ///< nx x nx, dynamics (read by the classic recursion and the fixed-size
    MatXU B;              ///< nx x nu   products; the square-root path reads only BAt)
    MatXX Q;              ///< nx x nx, state weight (QN at k = N)
    MatUU R;              ///< nu x nu, input weight
    MatXX P;              ///< nx x nx, cost-to-go Hessian of the Newton system
    MatUX K;              ///< nu x nx, H_k⁻¹ B_kᵀ P_{k+1} A_k (the input step is −K dq − H⁻¹ h)
    Eigen::LLT<MatUU> H;  ///< Cholesky of R̃_k + B_kᵀ P_{k+1} B_k
    MatWX BAt;            ///< nw x nx, [B_kᵀ; A_kᵀ] (A q + B u is its transpose's product with [u; q])
    /// nw x nw, lower Cholesky factor [L_u 0; L_xu L_x] of the stage matrix
    ///   W_k = blkdiag(R̃_k, Q̃_k) + [B_k A_k]ᵀ P_{k+1} [B_k A_k]   (square-root recursion),
    /// so L_x L_xᵀ = P_k. At k = N only L_x (Cholesky of Q̃_N); at k = 0 only L_u and L_xu are
    /// factored and the q-block keeps the lower triangle of W_xx (P_0 = W_xx − L_xu L_xuᵀ).
    /// Only the lower triangle is ever written: the strict upper one stays 0, as the triangular
    /// kernels of dense_mv.hpp need.
    MatWW W;
    VecW W_inv;                 ///< 1 / diag(L) of W's factored columns: the LQ sweeps multiply instead of divide
    bool diagonal = false;      ///< Q_k and R_k are diagonal
    Eigen::LLT<MatXX> q_check;  ///< convexity check of Q_k
    Eigen::LLT<MatUU> r_check;  ///< convexity check of R_k
  };

  Eigen::Index xi(int k) const { return static_cast<Eigen::Index>(k) * nx_; }                 ///< q_k in z
  Eigen::Index ui(int k) const { return static_cast<Eigen::Index>(N_ + 1) * nx_ + k * nu_; }  ///< u_k in z
  /// The stage-k state (xs) or input (us) segment of a per-variable or per-equality vector.
  template <class V>
  auto xs(V& v, int k) const {
    return v.template segment<NX>(xi(k), nx_);
  }
  template <class V>
  auto us(V& v, int k) const {
    return v.template segment<NU>(ui(k), nu_);
  }
  /// a b, coefficient-based for bounded sizes.
  template <class L, class R>
  static auto mul(const L& a, const R& b) {
    if constexpr (kBounded) {
      return a.lazyProduct(b);
    } else {
      return a * b;
    }
  }

  /// Stage blocks from P (upper, block-diagonal) and A (the SparseLayout row pattern). False if
  /// the structure differs. No allocation.
  bool extract_matrices(const SparseMatrix& P_upper, const SparseMatrix& A);
  // Its steps: Q_k, R_k from P; A_k, B_k from the dynamics rows of A (and the unit entries of
  // the initial-state and bound rows); [B A]ᵀ, the diagonal flags, diag(P) and ρ_p.
  bool extract_weights(const SparseMatrix& P_upper);
  bool extract_dynamics(const SparseMatrix& A);
  void classify_weights();
  /// The stage block of variable j (states 0..N, inputs N+1..2N) and its offset in the block.
  int block_of(int j, int& offset) const;
  /// Every Q_k and R_k positive semidefinite (within kConvexityTolerance). No allocation.
  bool check_convexity();
  /// x̂, c_k and the box bounds from l, u; validity flag. No allocation.
  void load_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u);
  /// Starting point: explicit warm start, shifted previous solution, or cold. No allocation.
  void initialize();
  /// Aᵀy, H z, r_d, r_e, r_pl, r_pu and μ with their norms. No allocation.
  void compute_residuals();
  /// Its two parts: the stage products of z and π (H z, the equality rows' part of Aᵀ y, r_e)
  /// and the rest (the box rows' part with λ and t, r_d, the norms, μ, the objective), which
  /// polishing recomputes alone where only λ and t changed. No allocation.
  void stage_products();
  void box_residuals();
  bool converged() const;
  /// The dual iterate as a Farkas certificate of box infeasibility (see RiccatiSettings).
  bool primal_infeasible() const;
  /// Factorization of the Newton system on H + D: the square-root recursion, or, when some
  /// P_k is only semidefinite (its Cholesky factor fails), the classic one. False if some H_k is
  /// not positive definite.
  bool factor();
  /// The same with the diagonal D already in dt_l_.
  bool factor_d();
  /// Polishing on the active set guessed from the last step (Tapia indicator): an augmented-
  /// Lagrangian solve of the equality-constrained LQ problem with the guessed boxes held at their bounds
  /// (one factorization of H + ρ_p on those components, kPolishSweeps vector sweeps). Keeps the
  /// point and returns true only if it passes the termination test; otherwise restores the
  /// iterate. The factorization is overwritten either way. No allocation.
  bool polish();
  // Its steps: the LQ problem with the guessed sides held (D = ρ_p there, the augmented-
  // Lagrangian sweeps, the held multipliers from stationarity; false on a failed factorization
  // or a non-finite point); the test of the point (signs, slacks from z, termination); the
  // guess corrected (false if nothing changed); the iterate's stage products put back.
  bool solve_held_guess();
  bool polished_point_passes();
  bool correct_guess();
  void restore_stage_products();
  /// The held side j's multiplier has the wrong sign.
  bool wrong_sign(int j) const;
  /// Copies the iterate (z, π, t, λ) to the keep_ vectors, or back with `restore`. No allocation.
  void keep_iterate(bool restore);
  /// Square-root Riccati recursion (Stage::W). False if a Cholesky factor fails.
  bool factor_sqrt();
  /// W_k's lower triangle ← blkdiag(R̃_k, Q̃_k) (Q̃_0 = Q_0; at k = N only Q̃_N): the start of
  /// stage k's factorization.
  void stage_start(int k);
  /// Classic Riccati recursion (Stage::P, K, H). False if some H_k is not positive definite.
  bool factor_classic();
  /// Newton step for the complementarity residuals rc_l_, rc_u_ (dz, dπ, dt, dλ).
  void newton_step();
  /// The LQ solve of newton_step with the square-root (sqrt_) or the classic factorization: dz, dπ.
  void lq_solve_sqrt();
  void lq_solve_classic();
  /// Largest α ≤ cap keeping t + α dt ≥ 0 and λ + α dλ ≥ 0.
  double max_step(double cap) const;
  /// (λ + α dλ)ᵀ(t + α dt) over the finite sides.
  double complementarity_at(double alpha) const;
  /// The iteration record of the last compute_residuals() after a step α (when recording).
  void record_iteration(int iteration, double alpha);
  void finish(SolveStatus status, int iterations);
  // The steps of solve(): the polishing attempt when the Tapia guess repeats or μ is near the
  // tolerance (true if it solved), the Mehrotra predictor-corrector direction (returns its step
  // length), the step.
  bool try_polish(int iter, int& polish_attempts);
  double predictor_corrector();
  void take_step(double alpha);

  RiccatiSettings settings_;
  RiccatiInfo& info_riccati_ = std::get<RiccatiInfo>(info_);
  SparseLayout layout_;
  int nx_, nu_, N_, ne_;
  bool convex_ = false;

  std::vector<Stage> stage_;  ///< N + 1
  // Factorization scratch.
  MatXU PB_;          ///< nx x nu
  MatXX PA_;          ///< nx x nx, P_{k+1} (A − B K)
  MatXX Acl_;         ///< nx x nx, A − B K
  MatUU Huu_;         ///< nu x nu, R̃ + Bᵀ P B
  MatUU Rt_;          ///< nu x nu, R̃ = R + D_u
  MatUX Hux_;         ///< nu x nx, R̃ K
  MatXX Psym_;        ///< nx x nx
  VecX w_;            ///< nx
  VecU hu_;           ///< nu
  VecU vu_;           ///< nu
  MatWX M_;           ///< nw x nx, [B A]ᵀ L_{k+1}
  VecW lw_;           ///< nw: [B A]ᵀ π_{k+1} in compute_residuals; [u_k; q_k] (or the step's) for [B A] products
  VecX w2_;           ///< nx
  bool sqrt_ = true;  ///< the last factorization is the square-root one
  /// xs(pr_, k + 1) = P_{k+1} r_e,k+1 for the square-root LQ solve: it depends only on the
  /// factorization and r_e, which the predictor and corrector share (pr_valid_; reset by a
  /// factorization and by compute_residuals).
  Eigen::VectorXd pr_;
  bool pr_valid_ = false;

  // Problem vectors.
  Eigen::VectorXd h_;              ///< n, linear cost (the sparse q)
  Eigen::VectorXd b_;              ///< ne = (N+1) nx, right-hand side of the equality rows (x̂, c_0..c_{N-1})
  Eigen::VectorXd lb_, ub_;        ///< n, box bounds (0 where absent; entries of q_0 always absent)
  Eigen::VectorXd has_l_, has_u_;  ///< n, 1 where the side is a constraint, else 0
  int n_constraints_ = 0;          ///< finite box sides
  Eigen::VectorXd h_diag_;         ///< n, diagonal of P (the weights' diagonals)

  // Iterates (sized n for every per-variable quantity, the q_0 entries unused).
  Eigen::VectorXd z_, pi_;                     ///< n, ne
  Eigen::VectorXd t_l_, t_u_, lam_l_, lam_u_;  ///< n
  // Residuals.
  Eigen::VectorXd hz_, aty_, r_d_, r_e_, r_pl_, r_pu_;  ///< n, n, n, ne, n, n
  Eigen::VectorXd atp_;                                 ///< n, the equality rows' part of Aᵀ y (Eᵀ π)
  double mu_ = 0.0;                                     ///< mean complementarity
  double gap_ = 0.0;                                    ///< t_lᵀλ_l + t_uᵀλ_u
  double comp_max_ = 0.0;                               ///< max_i λ_i t_i
  double lam_max_ = 0.0;                                ///< max_i λ_i
  double objective_ = 0.0;                              ///< ½ zᵀ H z + hᵀ z
  double norm_d_ = 0.0, norm_e_ = 0.0, norm_p_ = 0.0, norm_y_ = 0.0, norm_aty_ = 0.0;
  double scale_d_ = 0.0;  ///< max(‖H z‖∞, ‖h‖∞, ‖Aᵀy‖∞), of the stationarity test
  double scale_p_ = 0.0;  ///< max(‖z‖∞, ‖b‖∞), of the feasibility tests
  // Newton step.
  Eigen::VectorXd grad_, p_;                                       ///< n, ne: LQ gradient and affine cost-to-go terms
  Eigen::VectorXd dz_, dpi_;                                       ///< n, ne
  Eigen::VectorXd dt_l_, dt_u_, dlam_l_, dlam_u_;                  ///< n
  Eigen::VectorXd rc_l_, rc_u_;                                    ///< n, complementarity residuals of this step
  Eigen::VectorXd dt_l_aff_, dt_u_aff_, dlam_l_aff_, dlam_u_aff_;  ///< n, predictor step
  /// n: 1 / t and 1 / λ of the iterate (0 for λ on a side without a bound), set with D in
  /// factor(): the Newton steps and the step length multiply instead of divide.
  Eigen::VectorXd inv_tl_, inv_tu_, inv_ll_, inv_lu_;

  // Polishing: active-set guess (+1 upper, −1 lower, 0 none) of this and the last iteration,
  // penalty weights and the iterate kept while a polished point is tried.
  std::vector<signed char> guess_, last_guess_, tried_guess_;  ///< n (tried: the last polished guess)
  Eigen::VectorXd pen_, y_box_;                                ///< n
  double polish_rho_ = 0.0;  ///< ρ_p = kPolishPenalty · max(1, max diag(Q, R)), from extract_matrices
  Eigen::VectorXd keep_z_, keep_pi_, keep_tl_, keep_tu_, keep_ll_, keep_lu_;  ///< n, ne, n, n, n, n
  Eigen::VectorXd keep_hz_, keep_atp_, keep_re_;  ///< n, n, ne: the iterate's stage products
};

/// The stage shapes make_riccati_solver chooses from; every source of the solver instantiates the
/// members it defines for each of them.
#define MPC_RICCATI_INSTANTIATE                                                               \
  template class RiccatiSolver<4, 1, 4, 1>;                                                   \
  template class RiccatiSolver<8, 3, 8, 3>;                                                   \
  template class RiccatiSolver<Eigen::Dynamic, Eigen::Dynamic, kMaxStageSize, kMaxStageSize>; \
  template class RiccatiSolver<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

}  // namespace mpc::detail::riccati
