// Riccati-structured Mehrotra predictor-corrector interior-point method for the stage-wise QP
//   min Σ_{k=0}^{N} ½ q_kᵀ Q_k q_k + f_kᵀ q_k + Σ_{k=0}^{N-1} ½ u_kᵀ R_k u_k + g_kᵀ u_k
//   s.t. q_0 = x̂,  q_{k+1} = A_k q_k + B_k u_k + c_k,  lb ≤ z ≤ ub  (boxes on q_1..q_N, u_0..u_{N-1})
// with z = [q_0..q_N, u_0..u_{N-1}] (the sparse layout; Q_N is the terminal weight QN).
//
// Each finite box side gets a slack and a multiplier: z − lb − t_l = 0, ub − z − t_u = 0,
// t, λ ≥ 0, λ ∘ t = σμ. With π the multipliers of the equality rows in the sparse QP's sign
// (rows q_0 and q_{k+1} − A_k q_k − B_k u_k), the residuals are
//   r_d  = H z + h + Eᵀ π − λ_l + λ_u          (stationarity, = P x + q + Aᵀ y of the sparse QP)
//   r_e  = E z − b                             (initial state and dynamics)
//   r_pl = z − lb − t_l,  r_pu = ub − z − t_u,  r_cl = λ_l ∘ t_l − σμ,  r_cu = λ_u ∘ t_u − σμ.
// Eliminating dt and dλ from the Newton system leaves the equality-constrained LQ problem
//   (H + D) dz + Eᵀ dπ = −(r_d + (r_cl + λ_l ∘ r_pl) / t_l − (r_cu + λ_u ∘ r_pu) / t_u),  E dz = −r_e,
// D = λ_l / t_l + λ_u / t_u, which one backward Riccati recursion factors:
//   P_N = Q̃_N;  H_k = R̃_k + B_kᵀ P_{k+1} B_k,  K_k = H_k⁻¹ B_kᵀ P_{k+1} A_k,
//   P_k = Q̃_k + A_kᵀ P_{k+1} A_k − (B_kᵀ P_{k+1} A_k)ᵀ K_k.
// It is computed in square-root form (about half the flops; the compile-time stage shapes of
// the shipped robots keep the classic form, whose unrolled fixed-size products are faster
// there): with P_{k+1} = L_{k+1} L_{k+1}ᵀ (L lower triangular),
//   W_k = blkdiag(R̃_k, Q̃_k) + M Mᵀ,  M = [B_k A_k]ᵀ L_{k+1}   ((nu+nx) x nx, triangular product),
//   W_k = [L_u 0; L_xu L_x] [L_u 0; L_xu L_x]ᵀ  (in-place Cholesky factor),
// so H_k = L_u L_uᵀ, B_kᵀ P_{k+1} A_k = L_u L_xuᵀ and L_x L_xᵀ = P_k (the Schur complement): no
// explicit P_k, K_k or inverse. At k = 0 only L_u, L_xu are factored (q_0 is fixed, Q_0 may be
// singular). If a Cholesky factor fails (some P_k only semidefinite: singular weights on states
// without boxes) the classic recursion above is used for that factorization; the classic one
// forms P_k in Joseph form. Two vector sweeps (backward for the affine terms p_k, forward for
// dz) solve, with dπ_k = −(P_k dq_k + p_k); square-root form: l = [g_u; g_q] + [B A]ᵀ
// (P_{k+1} b_k + p_{k+1}), ℓ_u = L_u⁻¹ l_u, p_k = l_q − L_xu ℓ_u, du_k = −L_u⁻ᵀ (L_xuᵀ dq_k + ℓ_u).
// Then dt_l = dz + r_pl, dt_u = r_pu − dz, dλ = −(r_c + λ ∘ dt) / t.
// Mehrotra: an affine step (σ = 0) gives μ_aff, σ = (μ_aff / μ)³, and the corrector uses
// r_c = λ ∘ t + dλ_aff ∘ dt_aff − σμ with the same factorization. Safeguards: σμ is floored at
// a tenth of the complementarity the termination test needs (no collapse of active slacks to
// 1e-17, which would make D too large to factor and a poor warm start); when the corrector does
// not reduce tᵀλ the plain centred step (r_c = λ ∘ t − σμ) is taken; the fraction to the
// boundary is max(step_fraction, 1 − μ), at most 1 − 1e-5.
// Polishing (settings.polish): the Tapia indicator guesses a side active when its slack fell by
// a larger factor than its multiplier in the last step (t⁺/t < λ⁺/λ; scale-free, unlike λ > t,
// which compares a slack with a multiplier). When that guess is the same in two consecutive
// iterations, or once μ < kPolishNearMu · eps_abs (near the complementarity the termination
// test asks for; the guess not tried yet), the boxes of the guess are held at their bounds b
// by an augmented Lagrangian on one factorization of H + ρ_p (ρ_p on the held components, no
// barrier elsewhere): kPolishSweeps times z ← argmin f + yᵀ(z − b) + ½ρ_p‖z − b‖² subject to
// the dynamics (one LQ solve), y ← y + ρ_p (z − b), starting from the iterate's multipliers;
// then y_j = −(H z + h + Eᵀπ)_j on the held components. The point is kept if the multipliers
// have the right signs and it passes the termination test (slacks from z, so a violated bound
// counts as a primal residual); otherwise the guess is corrected (wrong-signed held sides
// released, violated free sides held) and solved again, up to kPolishCorrections times, before
// the iterate is restored and the iteration goes on.
// Termination and the infeasibility test are described at RiccatiSettings.
#include "mpc/solvers/riccati.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "solver_base.hpp"

#include "mpc/linalg/dense_mv.hpp"
#include "mpc/common/error.hpp"

namespace mpc {

namespace {

using Idx = Eigen::Index;
using detail::all_finite;

constexpr double kUnitTolerance = 1e-12;         ///< identity entries of A must be 1 within this
constexpr double kEqualityRowTolerance = 1e-9;   ///< |l − u| ≤ this · max(1, |l|) on equality rows
/// A weight block W counts as positive semidefinite if W + kConvexityTolerance · max(1, max |W_ii|) I
/// has a Cholesky factor.
constexpr double kConvexityTolerance = 1e-9;
constexpr double kColdSlackFloor = 1.0;          ///< smallest cold-start slack
constexpr double kDivergence = 1e30;             ///< iterates beyond this are a breakdown
constexpr double kMinBoundaryGap = 1e-5;         ///< 1 − the largest fraction to the boundary
constexpr int kMaxStageSize = 16;                ///< nx, nu up to this use stack-sized blocks
/// Polishing: penalty ρ_p = this · max(1, max diag H) on the guessed components, augmented-
/// Lagrangian sweeps per attempt (one suffices: the iterate's multipliers start it close and
/// the held components' multipliers are then recomputed exactly; more cost time, measured),
/// attempts per solve (each costs about one iteration, and one more per guess correction).
constexpr double kPolishPenalty = 1e8;
constexpr int kPolishSweeps = 1;
constexpr int kPolishMaxAttempts = 4;
/// Guess corrections per polishing attempt (wrong-signed held sides released, violated free
/// sides held, then solved again).
constexpr int kPolishCorrections = 2;
constexpr double kPolishNearMu = 100.0;        ///< polish once μ < this · eps_abs (1e-4 · max(1, max λ): slower)

/// Solver for stage blocks of NX states and NU inputs, each a compile-time size or
/// Eigen::Dynamic with at most MaxX / MaxU (Eigen::Dynamic: any size).
template <int NX, int NU, int MaxX, int MaxU>
class RiccatiSolver final : public detail::SolverBase {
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
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                     const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  const QpResult& solve() override;

 private:
  /// Per-stage data and factorization, k = 0..N (A, B, R, K, H unused at k = N).
  struct Stage {
    MatXX A;      ///< nx x nx, dynamics (read by the classic recursion and the fixed-size
    MatXU B;      ///< nx x nu   products; the square-root path reads only BAt)
    MatXX Q;      ///< nx x nx, state weight (QN at k = N)
    MatUU R;      ///< nu x nu, input weight
    MatXX P;      ///< nx x nx, cost-to-go Hessian of the Newton system
    MatUX K;      ///< nu x nx, H_k⁻¹ B_kᵀ P_{k+1} A_k (the input step is −K dq − H⁻¹ h)
    Eigen::LLT<MatUU> H;  ///< Cholesky of R̃_k + B_kᵀ P_{k+1} B_k
    MatWX BAt;    ///< nw x nx, [B_kᵀ; A_kᵀ] (A q + B u is its transpose's product with [u; q])
    /// nw x nw, lower Cholesky factor [L_u 0; L_xu L_x] of the stage matrix
    ///   W_k = blkdiag(R̃_k, Q̃_k) + [B_k A_k]ᵀ P_{k+1} [B_k A_k]   (square-root recursion),
    /// so L_x L_xᵀ = P_k. At k = N only L_x (Cholesky of Q̃_N); at k = 0 only L_u and L_xu are
    /// factored and the q-block keeps the lower triangle of W_xx (P_0 = W_xx − L_xu L_xuᵀ).
    /// Only the lower triangle is ever written: the strict upper one stays 0, as the triangular
    /// kernels of dense_mv.hpp need.
    MatWW W;
    VecW W_inv;  ///< 1 / diag(L) of W's factored columns: the LQ sweeps multiply instead of divide
    bool diagonal = false;      ///< Q_k and R_k are diagonal
    Eigen::LLT<MatXX> q_check;  ///< convexity check of Q_k
    Eigen::LLT<MatUU> r_check;  ///< convexity check of R_k
  };

  Eigen::Index xi(int k) const { return static_cast<Eigen::Index>(k) * nx_; }                  ///< q_k in z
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

  RiccatiSettings settings_;
  RiccatiInfo& info_riccati_ = std::get<RiccatiInfo>(info_);
  SparseLayout layout_;
  int nx_, nu_, N_, ne_;
  bool convex_ = false;

  std::vector<Stage> stage_;  ///< N + 1
  // Factorization scratch.
  MatXU PB_;   ///< nx x nu
  MatXX PA_;   ///< nx x nx, P_{k+1} (A − B K)
  MatXX Acl_;  ///< nx x nx, A − B K
  MatUU Huu_;  ///< nu x nu, R̃ + Bᵀ P B
  MatUU Rt_;   ///< nu x nu, R̃ = R + D_u
  MatUX Hux_;  ///< nu x nx, R̃ K
  MatXX Psym_; ///< nx x nx
  VecX w_;     ///< nx
  VecU hu_;    ///< nu
  VecU vu_;    ///< nu
  MatWX M_;    ///< nw x nx, [B A]ᵀ L_{k+1}
  VecW lw_;    ///< nw: [B A]ᵀ π_{k+1} in compute_residuals; [u_k; q_k] (or the step's) for [B A] products
  VecX w2_;    ///< nx
  bool sqrt_ = true;  ///< the last factorization is the square-root one
  /// xs(pr_, k + 1) = P_{k+1} r_e,k+1 for the square-root LQ solve: it depends only on the
  /// factorization and r_e, which the predictor and corrector share (pr_valid_; reset by a
  /// factorization and by compute_residuals).
  Eigen::VectorXd pr_;
  bool pr_valid_ = false;

  // Problem vectors.
  Eigen::VectorXd h_;      ///< n, linear cost (the sparse q)
  Eigen::VectorXd b_;      ///< ne = (N+1) nx, right-hand side of the equality rows (x̂, c_0..c_{N-1})
  Eigen::VectorXd lb_, ub_;        ///< n, box bounds (0 where absent; entries of q_0 always absent)
  Eigen::VectorXd has_l_, has_u_;  ///< n, 1 where the side is a constraint, else 0
  int n_constraints_ = 0;          ///< finite box sides
  Eigen::VectorXd h_diag_;         ///< n, diagonal of P (the weights' diagonals)

  // Iterates (sized n for every per-variable quantity, the q_0 entries unused).
  Eigen::VectorXd z_, pi_;                      ///< n, ne
  Eigen::VectorXd t_l_, t_u_, lam_l_, lam_u_;   ///< n
  // Residuals.
  Eigen::VectorXd hz_, aty_, r_d_, r_e_, r_pl_, r_pu_;  ///< n, n, n, ne, n, n
  Eigen::VectorXd atp_;  ///< n, the equality rows' part of Aᵀ y (Eᵀ π)
  double mu_ = 0.0;         ///< mean complementarity
  double gap_ = 0.0;        ///< t_lᵀλ_l + t_uᵀλ_u
  double comp_max_ = 0.0;   ///< max_i λ_i t_i
  double lam_max_ = 0.0;    ///< max_i λ_i
  double objective_ = 0.0;  ///< ½ zᵀ H z + hᵀ z
  double norm_d_ = 0.0, norm_e_ = 0.0, norm_p_ = 0.0, norm_y_ = 0.0, norm_aty_ = 0.0;
  double scale_d_ = 0.0;  ///< max(‖H z‖∞, ‖h‖∞, ‖Aᵀy‖∞), of the stationarity test
  double scale_p_ = 0.0;  ///< max(‖z‖∞, ‖b‖∞), of the feasibility tests
  // Newton step.
  Eigen::VectorXd grad_, p_;                    ///< n, ne: LQ gradient and affine cost-to-go terms
  Eigen::VectorXd dz_, dpi_;                    ///< n, ne
  Eigen::VectorXd dt_l_, dt_u_, dlam_l_, dlam_u_;  ///< n
  Eigen::VectorXd rc_l_, rc_u_;                 ///< n, complementarity residuals of this step
  Eigen::VectorXd dt_l_aff_, dt_u_aff_, dlam_l_aff_, dlam_u_aff_;  ///< n, predictor step
  /// n: 1 / t and 1 / λ of the iterate (0 for λ on a side without a bound), set with D in
  /// factor(): the Newton steps and the step length multiply instead of divide.
  Eigen::VectorXd inv_tl_, inv_tu_, inv_ll_, inv_lu_;

  // Polishing: active-set guess (+1 upper, −1 lower, 0 none) of this and the last iteration,
  // penalty weights and the iterate kept while a polished point is tried.
  std::vector<signed char> guess_, last_guess_, tried_guess_;  ///< n (tried: the last polished guess)
  Eigen::VectorXd pen_, y_box_;                  ///< n
  double polish_rho_ = 0.0;  ///< ρ_p = kPolishPenalty · max(1, max diag(Q, R)), from extract_matrices
  Eigen::VectorXd keep_z_, keep_pi_, keep_tl_, keep_tu_, keep_ll_, keep_lu_;  ///< n, ne, n, n, n, n
  Eigen::VectorXd keep_hz_, keep_atp_, keep_re_;  ///< n, n, ne: the iterate's stage products
};

template <int NX, int NU, int MaxX, int MaxU>
RiccatiSolver<NX, NU, MaxX, MaxU>::RiccatiSolver(const SparseLayout& layout, const RiccatiSettings& settings)
    : SolverBase(RiccatiInfo{}, settings.max_iter + 1, layout.n(), layout.m()),
      settings_(settings),
      layout_(layout),
      nx_(layout.nx),
      nu_(layout.nu),
      N_(layout.N),
      ne_((layout.N + 1) * layout.nx) {
  stage_.resize(static_cast<std::size_t>(N_) + 1);
  for (Stage& s : stage_) {
    s.A = MatXX::Zero(nx_, nx_);
    s.B = MatXU::Zero(nx_, nu_);
    s.Q = MatXX::Zero(nx_, nx_);
    s.R = MatUU::Zero(nu_, nu_);
    s.P = MatXX::Zero(nx_, nx_);
    s.K = MatUX::Zero(nu_, nx_);
    s.BAt = MatWX::Zero(nu_ + nx_, nx_);
    s.W = MatWW::Zero(nu_ + nx_, nu_ + nx_);
    s.W_inv = VecW::Zero(nu_ + nx_);
    // Computing once on an identity sizes each factor's storage; later compute() reuses it.
    s.H.compute(MatUU::Identity(nu_, nu_));
    s.q_check.compute(MatXX::Identity(nx_, nx_));
    s.r_check.compute(MatUU::Identity(nu_, nu_));
  }
  PB_ = MatXU::Zero(nx_, nu_);
  PA_ = MatXX::Zero(nx_, nx_);
  Acl_ = MatXX::Zero(nx_, nx_);
  Rt_ = MatUU::Zero(nu_, nu_);
  Huu_ = MatUU::Zero(nu_, nu_);
  Hux_ = MatUX::Zero(nu_, nx_);
  Psym_ = MatXX::Zero(nx_, nx_);
  w_ = VecX::Zero(nx_);
  hu_ = VecU::Zero(nu_);
  vu_ = VecU::Zero(nu_);
  M_ = MatWX::Zero(nu_ + nx_, nx_);
  lw_ = VecW::Zero(nu_ + nx_);
  w2_ = VecX::Zero(nx_);
  for (Eigen::VectorXd* v : {&h_, &h_diag_, &lb_, &ub_, &has_l_, &has_u_, &z_, &t_l_, &t_u_, &lam_l_, &lam_u_, &hz_, &aty_,
                             &r_d_, &r_pl_, &r_pu_, &grad_, &dz_, &dt_l_, &dt_u_, &dlam_l_, &dlam_u_, &rc_l_, &rc_u_,
                             &dt_l_aff_, &dt_u_aff_, &dlam_l_aff_, &dlam_u_aff_, &inv_tl_, &inv_tu_, &inv_ll_,
                             &inv_lu_}) {
    *v = Eigen::VectorXd::Zero(n_);
  }
  for (Eigen::VectorXd* v : {&b_, &pi_, &r_e_, &p_, &dpi_, &pr_}) *v = Eigen::VectorXd::Zero(ne_);
  guess_.assign(static_cast<std::size_t>(n_), 0);
  last_guess_.assign(static_cast<std::size_t>(n_), 0);
  tried_guess_.assign(static_cast<std::size_t>(n_), 0);
  for (Eigen::VectorXd* v : {&pen_, &y_box_, &keep_z_, &keep_tl_, &keep_tu_, &keep_ll_, &keep_lu_, &atp_, &keep_hz_,
                             &keep_atp_}) {
    *v = Eigen::VectorXd::Zero(n_);
  }
  keep_pi_ = Eigen::VectorXd::Zero(ne_);
  keep_re_ = Eigen::VectorXd::Zero(ne_);
  result_.x = Eigen::VectorXd::Zero(n_);
  result_.y = Eigen::VectorXd::Zero(m_);
  result_.primal_infeasibility_certificate = Eigen::VectorXd::Zero(m_);
  result_.dual_infeasibility_certificate = Eigen::VectorXd::Zero(n_);
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::extract_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (P_upper.rows() != n_ || P_upper.cols() != n_ || A.rows() != m_ || A.cols() != n_) return false;
  if (!P_upper.isCompressed() || !A.isCompressed()) return false;
  for (Stage& s : stage_) {
    s.A.setZero();
    s.B.setZero();
    s.Q.setZero();
    s.R.setZero();
  }
  const int nx = nx_, nu = nu_, N = N_;
  const int n_states = (N + 1) * nx;
  // Stage of a variable: states 0..N, inputs N+1..2N; offset inside its block.
  auto block_of = [&](int j, int& off) {
    if (j < n_states) {
      off = j % nx;
      return j / nx;
    }
    off = (j - n_states) % nu;
    return N + 1 + (j - n_states) / nu;
  };

  // P = blkdiag(Q_0, ..., Q_N, R_0, ..., R_{N-1}), upper triangle.
  {
    const int* outer = P_upper.outerIndexPtr();
    const int* inner = P_upper.innerIndexPtr();
    const double* val = P_upper.valuePtr();
    for (int j = 0; j < n_; ++j) {
      int oj = 0;
      const int bj = block_of(j, oj);
      for (int p = outer[j]; p < outer[j + 1]; ++p) {
        const int i = inner[p];
        if (i > j) return false;
        int oi = 0;
        const int bi = block_of(i, oi);
        if (bi != bj) {
          if (val[p] != 0.0) return false;  // coupling between stages: not this structure
          continue;
        }
        if (bj <= N) {
          stage_[bj].Q(oi, oj) = val[p];
          stage_[bj].Q(oj, oi) = val[p];
        } else {
          stage_[bj - N - 1].R(oi, oj) = val[p];
          stage_[bj - N - 1].R(oj, oi) = val[p];
        }
      }
    }
  }

  // A: rows 0..nx-1 select q_0; rows (k+1) nx + i are q_{k+1,i} − A_k(i,:) q_k − B_k(i,:) u_k;
  // bound row (N+1) nx + r selects z_{nx + r}.
  {
    const int* outer = A.outerIndexPtr();
    const int* inner = A.innerIndexPtr();
    const double* val = A.valuePtr();
    int units = 0;
    for (int j = 0; j < n_; ++j) {
      int oj = 0;
      const int bj = block_of(j, oj);
      for (int p = outer[j]; p < outer[j + 1]; ++p) {
        const int r = inner[p];
        const double v = val[p];
        if (r < n_states) {
          const int row_block = r / nx;  // 0: initial state, k + 1: dynamics of stage k
          const int i = r % nx;
          if (bj == row_block && oj == i) {  // coefficient of q_{k+1,i} (or q_{0,i})
            if (std::abs(v - 1.0) > kUnitTolerance) return false;
            ++units;
          } else if (row_block >= 1 && bj == row_block - 1) {
            stage_[bj].A(i, oj) = -v;
          } else if (row_block >= 1 && bj == N + 1 + row_block - 1) {
            stage_[row_block - 1].B(i, oj) = -v;
          } else if (v != 0.0) {
            return false;
          }
        } else {
          if (j == nx + (r - n_states)) {
            if (std::abs(v - 1.0) > kUnitTolerance) return false;
            ++units;
          } else if (v != 0.0) {
            return false;
          }
        }
      }
    }
    if (units != n_states + (n_ - nx)) return false;
  }
  for (Stage& s : stage_) {
    s.BAt.topRows(nu) = s.B.transpose();
    s.BAt.bottomRows(nx) = s.A.transpose();
  }
  // Diagonal weights (the usual MPC tuning; QN from the Riccati equation is dense): their
  // products are elementwise and the stage matrices start from their diagonals, which keeps
  // the dense Q_k, R_k out of the cache.
  for (int k = 0; k <= N; ++k) {
    Stage& s = stage_[k];
    s.diagonal = true;
    for (int c = 0; c < nx; ++c) {
      for (int i = 0; i < nx; ++i) s.diagonal = s.diagonal && (i == c || s.Q(i, c) == 0.0);
    }
    for (int c = 0; k < N && c < nu; ++c) {
      for (int i = 0; i < nu; ++i) s.diagonal = s.diagonal && (i == c || s.R(i, c) == 0.0);
    }
    xs(h_diag_, k) = s.Q.diagonal();
    if (k < N) us(h_diag_, k) = s.R.diagonal();
  }
  double hmax = 1.0;
  for (int k = 0; k <= N; ++k) {
    hmax = std::max(hmax, stage_[k].Q.diagonal().cwiseAbs().maxCoeff());
    if (k < N) hmax = std::max(hmax, stage_[k].R.diagonal().cwiseAbs().maxCoeff());
  }
  polish_rho_ = kPolishPenalty * hmax;
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::check_convexity() {
  for (int k = 0; k <= N_; ++k) {
    Stage& s = stage_[k];
    const double sx = kConvexityTolerance * std::max(1.0, s.Q.diagonal().cwiseAbs().maxCoeff());
    PA_ = s.Q;
    PA_.diagonal().array() += sx;
    s.q_check.compute(PA_);
    if (s.q_check.info() != Eigen::Success) return false;
    if (k == N_) break;
    const double su = kConvexityTolerance * std::max(1.0, s.R.diagonal().cwiseAbs().maxCoeff());
    Huu_ = s.R;
    Huu_.diagonal().array() += su;
    s.r_check.compute(Huu_);
    if (s.r_check.info() != Eigen::Success) return false;
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
SolveStatus RiccatiSolver<NX, NU, MaxX, MaxU>::setup(const Qp& qp) {
  if (!begin_setup(qp, n_, m_)) return setup_status_;
  if (qp.n() != n_ || qp.m() != m_ || !extract_matrices(qp.P, qp.A)) return end_setup(SolveStatus::invalid_input);
  convex_ = check_convexity();
  h_ = qp.q;
  load_bounds(qp.l, qp.u);
  return end_setup(convex_ ? SolveStatus::unsolved : SolveStatus::non_convex);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::update_q(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!accepts_data()) return;
  check_q_size(q);
  h_ = q;
  q_valid_ = all_finite(h_);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                                              const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!accepts_data()) return;
  check_bounds_size(l, u);
  load_bounds(l, u);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::load_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                                            const Eigen::Ref<const Eigen::VectorXd>& u) {
  bounds_valid_ = true;
  // Equality rows: x̂ and c_k, l = u required.
  for (int i = 0; i < ne_; ++i) {
    const double li = l[i], ui = u[i];
    if (!std::isfinite(li) || !std::isfinite(ui) || std::abs(li) >= kInfinity ||
        std::abs(ui - li) > kEqualityRowTolerance * std::max(1.0, std::abs(li))) {
      bounds_valid_ = false;
      b_[i] = 0.0;
      continue;
    }
    b_[i] = li;
  }
  // Box rows: bound row ne + r constrains z_{nx + r}.
  n_constraints_ = 0;
  for (int j = 0; j < nx_; ++j) {
    lb_[j] = ub_[j] = has_l_[j] = has_u_[j] = 0.0;
  }
  for (int j = nx_; j < n_; ++j) {
    const int row = ne_ + (j - nx_);
    const double li = l[row], ui = u[row];
    if (std::isnan(li) || std::isnan(ui) || li > ui || li >= kInfinity || ui <= -kInfinity) bounds_valid_ = false;
    const bool fl = li > -kInfinity && li < kInfinity;
    const bool fu = ui < kInfinity && ui > -kInfinity;
    has_l_[j] = fl ? 1.0 : 0.0;
    has_u_[j] = fu ? 1.0 : 0.0;
    lb_[j] = fl ? li : 0.0;
    ub_[j] = fu ? ui : 0.0;
    n_constraints_ += (fl ? 1 : 0) + (fu ? 1 : 0);
  }
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (!accepts_data()) return false;
  if (!all_finite(P_upper) || !all_finite(A)) return false;
  if (!extract_matrices(P_upper, A)) {
    setup_status_ = SolveStatus::invalid_input;  // stage data now inconsistent: a new setup is needed
    return false;
  }
  convex_ = check_convexity();
  setup_status_ = convex_ ? SolveStatus::unsolved : SolveStatus::non_convex;
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::initialize() {
  const int nx = nx_, N = N_;
  bool warm = false;
  if (warm_pending_) {
    z_ = warm_x_;
    pi_ = warm_y_.head(ne_);
    for (int j = nx; j < n_; ++j) {
      const double y = warm_y_[ne_ + (j - nx)];
      lam_l_[j] = std::max(-y, 0.0);
      lam_u_[j] = std::max(y, 0.0);
    }
    warm_pending_ = false;
    warm = true;
  } else if (settings_.warm_start && have_solution_) {
    // Shift by one stage in place: q_k ← q_{k+1}, u_k ← u_{k+1}, last stage repeated.
    for (int k = 0; k < N; ++k) {
      xs(z_, k) = xs(z_, k + 1);
      xs(pi_, k) = xs(pi_, k + 1);
      if (k >= 1) {
        xs(lam_l_, k) = xs(lam_l_, k + 1);
        xs(lam_u_, k) = xs(lam_u_, k + 1);
      }
    }
    for (int k = 0; k + 1 < N; ++k) {
      us(z_, k) = us(z_, k + 1);
      us(lam_l_, k) = us(lam_l_, k + 1);
      us(lam_u_, k) = us(lam_u_, k + 1);
    }
    warm = true;
  } else {
    z_.setZero();
    pi_.setZero();
  }
  xs(z_, 0) = xs(b_, 0);  // q_0 = x̂
  lam_l_.head(nx).setZero();
  lam_u_.head(nx).setZero();

  // Cold start: complementarity μ₀ = max(mu0, ‖H z₀ + h‖∞) (z₀ = (x̂, 0, ..., 0)), so the box
  // multipliers start at the scale of the cost gradient they balance.
  double mu0 = settings_.mu0;
  if (!warm) {
    w_.noalias() = mul(stage_[0].Q, xs(z_, 0));
    w_ += xs(h_, 0);
    mu0 = std::max({mu0, w_.template lpNorm<Eigen::Infinity>(),
                    h_.tail(n_ - nx).template lpNorm<Eigen::Infinity>()});
  }
  // Slacks from the box residuals, floored; multipliers of absent sides zero.
  const double floor_t = warm ? settings_.warm_push : kColdSlackFloor;
  for (int j = nx; j < n_; ++j) {
    const double zj = z_[j];
    if (has_l_[j] != 0.0) {
      t_l_[j] = std::max(zj - lb_[j], floor_t);
      lam_l_[j] = warm ? std::max(lam_l_[j], settings_.warm_push) : mu0 / t_l_[j];
    } else {
      t_l_[j] = 1.0;
      lam_l_[j] = 0.0;
    }
    if (has_u_[j] != 0.0) {
      t_u_[j] = std::max(ub_[j] - zj, floor_t);
      lam_u_[j] = warm ? std::max(lam_u_[j], settings_.warm_push) : mu0 / t_u_[j];
    } else {
      t_u_[j] = 1.0;
      lam_u_[j] = 0.0;
    }
  }
  for (int j = 0; j < nx; ++j) t_l_[j] = t_u_[j] = 1.0;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::compute_residuals() {
  stage_products();
  box_residuals();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::stage_products() {
  pr_valid_ = false;
  const int nx = nx_, N = N_;
  // H z and the equality part of Aᵀ y (atp_): rows q_0 and q_{k+1} − A_k q_k − B_k u_k with
  // multipliers π. r_e = E z − b.
  r_e_.head(nx) = z_.head(nx) - b_.head(nx);
  if constexpr (kFixed) {
    for (int k = 0; k <= N; ++k) {
      const Stage& s = stage_[k];
      xs(hz_, k).noalias() = mul(s.Q, xs(z_, k));
      xs(atp_, k) = xs(pi_, k);
      if (k < N) {
        us(hz_, k).noalias() = mul(s.R, us(z_, k));
        xs(atp_, k).noalias() -= mul(s.A.transpose(), xs(pi_, k + 1));
        us(atp_, k).setZero();
        us(atp_, k).noalias() -= mul(s.B.transpose(), xs(pi_, k + 1));
        auto r = xs(r_e_, k + 1);
        r = xs(z_, k + 1) - xs(b_, k + 1);
        r.noalias() -= mul(s.A, xs(z_, k));
        r.noalias() -= mul(s.B, us(z_, k));
      }
    }
  } else {
    using detail::Store;
    const Idx nu = nu_, nw = nu_ + nx_;
    for (int k = 0; k <= N; ++k) {
      const Stage& s = stage_[k];
      if (s.diagonal) {
        xs(hz_, k) = xs(h_diag_, k).cwiseProduct(xs(z_, k));
      } else {
        detail::gemv_n<Store::assign>(nx, nx, s.Q.data(), nx, &z_[xi(k)], &hz_[xi(k)]);
      }
      xs(atp_, k) = xs(pi_, k);
      if (k < N) {
        if (s.diagonal) {
          us(hz_, k) = us(h_diag_, k).cwiseProduct(us(z_, k));
        } else {
          detail::gemv_n<Store::assign>(nu, nu, s.R.data(), nu, &z_[ui(k)], &hz_[ui(k)]);
        }
        // [B_kᵀ; A_kᵀ] π_{k+1}, one product.
        detail::gemv_n<Store::assign>(nw, nx, s.BAt.data(), nw, &pi_[xi(k + 1)], lw_.data());
        xs(atp_, k) -= lw_.tail(nx);
        us(atp_, k) = -lw_.head(nu);
        auto r = xs(r_e_, k + 1);
        r = xs(z_, k + 1) - xs(b_, k + 1);
        lw_.head(nu) = us(z_, k);
        lw_.tail(nx) = xs(z_, k);
        detail::gemv_t<Store::sub>(nw, nx, s.BAt.data(), nw, lw_.data(), r.data());  // − [B A] [u; q]
      }
    }
  }
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::box_residuals() {
  // Box part of Aᵀ y (y = λ_u − λ_l), r_d, box residuals and μ, as whole-vector expressions
  // (vectorized; a loop over the members' arrays is not: the compiler cannot rule out their
  // aliasing): the q_0 entries have no bounds (has = 0, λ = 0, t = 1), so they add nothing to
  // the box terms.
  const auto lam_l = lam_l_.array(), lam_u = lam_u_.array(), t_l = t_l_.array(), t_u = t_u_.array();
  aty_.array() = atp_.array() + (lam_u - lam_l);
  r_d_.array() = hz_.array() + h_.array() + aty_.array();
  r_pl_.array() = has_l_.array() * (z_.array() - lb_.array() - t_l);
  r_pu_.array() = has_u_.array() * (ub_.array() - z_.array() - t_u);
  const double comp = (lam_l * t_l + lam_u * t_u).sum();
  const double cmax = std::max({0.0, (lam_l * t_l).maxCoeff(), (lam_u * t_u).maxCoeff()});
  const double lmax = std::max({0.0, lam_l.maxCoeff(), lam_u.maxCoeff()});
  const double nd = r_d_.lpNorm<Eigen::Infinity>();
  const double nhz = hz_.lpNorm<Eigen::Infinity>();
  const double nh = h_.lpNorm<Eigen::Infinity>();
  const double np = std::max(r_pl_.lpNorm<Eigen::Infinity>(), r_pu_.lpNorm<Eigen::Infinity>());
  const double ny = (lam_u - lam_l).abs().maxCoeff();
  const double naty = aty_.lpNorm<Eigen::Infinity>();
  mu_ = n_constraints_ > 0 ? comp / n_constraints_ : 0.0;
  gap_ = comp;
  comp_max_ = cmax;
  objective_ = (z_.array() * (0.5 * hz_.array() + h_.array())).sum();
  norm_d_ = nd;
  norm_p_ = np;
  norm_e_ = r_e_.lpNorm<Eigen::Infinity>();
  norm_y_ = std::max(ny, pi_.lpNorm<Eigen::Infinity>());
  norm_aty_ = naty;
  lam_max_ = lmax;
  scale_d_ = std::max({nhz, nh, naty});
  scale_p_ = std::max(z_.lpNorm<Eigen::Infinity>(), b_.lpNorm<Eigen::Infinity>());
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::converged() const {
  const double eps = settings_.eps_abs;
  const double dual_tol = eps + settings_.eps_rel * scale_d_;
  const double prim_tol = eps + settings_.eps_rel * scale_p_;
  return norm_d_ <= dual_tol && norm_e_ <= prim_tol && norm_p_ <= prim_tol &&
         comp_max_ <= eps * std::max(1.0, lam_max_) &&
         gap_ <= settings_.eps_gap * std::max(1.0, std::abs(objective_));
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::primal_infeasible() const {
  const double eps = settings_.eps_prim_inf;
  if (!(norm_y_ > 0.0) || norm_aty_ > eps * norm_y_) return false;
  // Support function of [l, u] at y: bᵀπ on the equality rows, ub max(y, 0) + lb min(y, 0) on the
  // boxes (a side without bound has zero multiplier, so the sum stays finite).
  double support = b_.dot(pi_);
  for (int j = nx_; j < n_; ++j) support += ub_[j] * lam_u_[j] - lb_[j] * lam_l_[j];
  return support <= -eps * norm_y_;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor() {
  // D = λ_l / t_l + λ_u / t_u, stored in dt_l_ as scratch (the Newton step overwrites it).
  // A side without a bound has t = 1 and λ = 0: its 1 / λ is taken as 0 (its steps are 0).
  inv_tl_.array() = t_l_.array().inverse();
  inv_tu_.array() = t_u_.array().inverse();
  inv_ll_.array() = has_l_.array() / (lam_l_.array() + (1.0 - has_l_.array()));
  inv_lu_.array() = has_u_.array() / (lam_u_.array() + (1.0 - has_u_.array()));
  dt_l_.array() = lam_l_.array() * inv_tl_.array() + lam_u_.array() * inv_tu_.array();  // D
  return factor_d();
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor_d() {
  pr_valid_ = false;
  // The compile-time stage shapes (the shipped robots) are fastest with the classic recursion's
  // unrolled fixed-size products; every other shape with the square-root form, which needs
  // about half the flops ([B A]ᵀ L triangular, a rank update and one Cholesky factor; random
  // class nx 10, stack-sized stages: −25 % per solve against the classic one).
  if constexpr (kFixed) {
    sqrt_ = false;
  } else {
    sqrt_ = factor_sqrt();
    if (sqrt_) return true;
  }
  return factor_classic();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::stage_start(int k) {
  // Diagonal weights: zeros (a whole-matrix fill, vectorized) and the diagonal. Otherwise the
  // lower triangles of R and Q column by column over contiguous segments (Eigen's triangular
  // assignment is not vectorized). The D_q part only for k ≥ 1 (q_0 is fixed).
  const Idx nx = nx_, nu = nu_, nw = nu_ + nx_;
  Stage& s = stage_[k];
  const auto& D = dt_l_;
  const double dq = k >= 1 ? 1.0 : 0.0;
  if (s.diagonal) {
    s.W.setZero();
    auto d = s.W.diagonal();
    if (k < N_) d.head(nu) = us(h_diag_, k) + us(D, k);
    d.tail(nx) = xs(h_diag_, k) + dq * xs(D, k);
    return;
  }
  const Idx ldw = s.W.outerStride();
  double* __restrict w = s.W.data();
  const double* __restrict r = s.R.data();
  const double* __restrict q = s.Q.data();
  for (Idx c = 0; k < N_ && c < nu; ++c) {  // (stage N has no input block)
    double* __restrict wc = w + c * ldw;
    for (Idx i = c; i < nu; ++i) wc[i] = r[i + c * nu];
    for (Idx i = nu; i < nw; ++i) wc[i] = 0.0;
    wc[c] += D[ui(k) + c];
  }
  for (Idx c = 0; c < nx; ++c) {
    double* __restrict wc = w + (nu + c) * ldw + nu;
    for (Idx i = c; i < nx; ++i) wc[i] = q[i + c * nx];
    wc[c] += dq * D[xi(k) + c];
  }
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor_sqrt() {
  using Eigen::Lower;
  using detail::Store;
  const Idx nx = nx_, nu = nu_, nw = nu_ + nx_;
  const int N = N_;
  {
    Stage& s = stage_[N];
    stage_start(N);
    if (!detail::potrf_l(nx, nx, &s.W(nu, nu), s.W.outerStride())) return false;
  }
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride(), ldl = stage_[k + 1].W.outerStride();
    const double* Ln = &stage_[k + 1].W(nu, nu);  // L_{k+1}, lower (its strict upper triangle is 0)
    // M = [B A]ᵀ L_{k+1} (L is lower triangular).
    detail::trmm_rl(nw, nx, s.BAt.data(), nw, Ln, ldl, M_.data(), nw);
    // W_k = blkdiag(R̃, Q̃) + M Mᵀ (lower triangle only), then its Cholesky factor in place.
    stage_start(k);
    if (k >= 1) {
      // The rank update fused into the factorization's column blocks.
      if (!detail::potrf_l(nw, nw, s.W.data(), ldw, M_.data(), nw, nx, s.W_inv.data())) return false;
    } else {
      // At k = 0 only L_u and L_xu: q_0 is fixed, P_0 is only needed as W_xx − L_xu L_xuᵀ (for
      // dπ_0), never factored, but W_xx needs its rank update.
      detail::gemm_nt<Store::add, true>(nw, nw, nx, M_.data(), nw, M_.data(), 1, nw, s.W.data(), ldw);
      if (!detail::potrf_l(nw, nu, s.W.data(), ldw, nullptr, 0, 0, s.W_inv.data())) return false;
    }
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor_classic() {
  const int N = N_;
  const auto& D = dt_l_;
  {
    Stage& s = stage_[N];
    s.P = s.Q;
    s.P.diagonal() += xs(D, N);
  }
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = stage_[k];
    const MatXX& Pn = stage_[k + 1].P;
    PB_.noalias() = mul(Pn, s.B);
    Rt_ = s.R;
    Rt_.diagonal() += us(D, k);
    Huu_ = Rt_;
    Huu_.noalias() += mul(s.B.transpose(), PB_);
    s.H.compute(Huu_);
    if (s.H.info() != Eigen::Success) return false;
    s.K.noalias() = mul(PB_.transpose(), s.A);
    s.H.solveInPlace(s.K);
    // Joseph form P_k = Q̃_k + (A − B K)ᵀ P_{k+1} (A − B K) + Kᵀ R̃_k K: equal to
    // Q̃ + AᵀPA − (BᵀPA)ᵀK, but a sum of PSD terms, so P stays PSD when D grows huge.
    Acl_ = s.A;
    Acl_.noalias() -= mul(s.B, s.K);
    PA_.noalias() = mul(Pn, Acl_);
    Psym_ = s.Q;
    if (k >= 1) Psym_.diagonal() += xs(D, k);
    Psym_.noalias() += mul(Acl_.transpose(), PA_);
    Hux_.noalias() = mul(Rt_, s.K);
    Psym_.noalias() += mul(s.K.transpose(), Hux_);
    s.P = 0.5 * (Psym_ + Psym_.transpose());
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::keep_iterate(bool restore) {
  const std::pair<Eigen::VectorXd*, Eigen::VectorXd*> kept[] = {
      {&z_, &keep_z_}, {&pi_, &keep_pi_}, {&t_l_, &keep_tl_}, {&t_u_, &keep_tu_}, {&lam_l_, &keep_ll_}, {&lam_u_, &keep_lu_}};
  for (const auto& [v, k] : kept) {
    if (restore) {
      *v = *k;
    } else {
      *k = *v;
    }
  }
}

template <int NX, int NU, int MaxX, int MaxU>
[[gnu::noinline]]  // rarely taken: kept out of solve()'s hot loop
bool RiccatiSolver<NX, NU, MaxX, MaxU>::polish() {
  const int nx = nx_;
  keep_iterate(false);
  // The iterate's stage products (compute_residuals ran on it just before): each round starts
  // from them, and the steps below that change only λ and t recompute only the box part.
  keep_hz_ = hz_;
  keep_atp_ = atp_;
  keep_re_ = r_e_;
  auto restore_products = [&] {
    hz_ = keep_hz_;
    atp_ = keep_atp_;
    r_e_ = keep_re_;
    pr_valid_ = false;
  };
  const double rho = polish_rho_;
  auto& D = dt_l_;
  for (int round = 0; round <= kPolishCorrections; ++round) {
    if (round > 0) {  // a corrected guess starts from the iterate again
      keep_iterate(true);
      restore_products();
    }
    // D = ρ_p on the guessed components, 0 elsewhere (no barrier); y = λ_u − λ_l of the iterate.
    for (int j = 0; j < n_; ++j) {
      const signed char g = guess_[static_cast<std::size_t>(j)];
      D[j] = g != 0 ? rho : 0.0;
      pen_[j] = g > 0 ? ub_[j] : (g < 0 ? lb_[j] : 0.0);  // the bound held
      y_box_[j] = g > 0 ? lam_u_[j] : (g < 0 ? -lam_l_[j] : 0.0);
    }
    bool ok = factor_d();
    // Augmented Lagrangian: z ← argmin f + yᵀ(z − b) + ½ ρ_p ‖z − b‖² s.t. dynamics (one exact
    // Newton step on the quadratic), then y ← y + ρ_p (z − b), on the guessed components.
    for (int c = 0; ok && c < kPolishSweeps; ++c) {
      for (int j = nx; j < n_; ++j) {
        lam_u_[j] = std::max(y_box_[j], 0.0);
        lam_l_[j] = std::max(-y_box_[j], 0.0);
      }
      if (c == 0) {
        box_residuals();  // z and π are the iterate's
      } else {
        compute_residuals();
      }
      for (int j = 0; j < n_; ++j) grad_[j] = r_d_[j] + D[j] * (z_[j] - pen_[j]);
      if (sqrt_) {
        lq_solve_sqrt();
      } else {
        lq_solve_classic();
      }
      z_ += dz_;
      pi_ += dpi_;
      for (int j = nx; j < n_; ++j) {
        if (guess_[static_cast<std::size_t>(j)] != 0) y_box_[j] += D[j] * (z_[j] - pen_[j]);
      }
      ok = all_finite(z_) && all_finite(pi_);
    }
    if (!ok) break;
    // The multipliers of the held components take up their stationarity residual exactly
    // (y_j = −(H z + h + Eᵀπ)_j), so the rounding of the large penalty stays out of it.
    for (int j = nx; j < n_; ++j) {
      lam_u_[j] = std::max(y_box_[j], 0.0);
      lam_l_[j] = std::max(-y_box_[j], 0.0);
    }
    compute_residuals();
    for (int j = nx; j < n_; ++j) {
      if (guess_[static_cast<std::size_t>(j)] != 0) y_box_[j] -= r_d_[j];
    }
    // The polished point: multipliers on the guessed sides with the right sign, slacks from z
    // (a violated bound shows as a primal residual), then the usual termination test.
    auto wrong_sign = [&](int j) {
      const signed char g = guess_[static_cast<std::size_t>(j)];
      return (g > 0 && y_box_[j] < 0.0) || (g < 0 && y_box_[j] > 0.0);
    };
    bool signs = true;
    for (int j = nx; j < n_; ++j) signs = signs && !wrong_sign(j);
    if (signs) {
      for (int j = nx; j < n_; ++j) {
        const signed char g = guess_[static_cast<std::size_t>(j)];
        lam_u_[j] = g > 0 ? y_box_[j] : 0.0;
        lam_l_[j] = g < 0 ? -y_box_[j] : 0.0;
        t_l_[j] = has_l_[j] != 0.0 ? std::max(z_[j] - lb_[j], 0.0) : 1.0;
        t_u_[j] = has_u_[j] != 0.0 ? std::max(ub_[j] - z_[j], 0.0) : 1.0;
      }
      box_residuals();  // z and π as just computed
      if (converged()) return true;
    }
    // Correct the guess as a primal-dual active-set step would: release the held sides whose
    // multiplier has the wrong sign, hold the free sides the point violates (by more than
    // eps_abs); the next round costs one more factorization instead of further iterations.
    bool changed = false;
    for (int j = nx; j < n_; ++j) {
      signed char& g = guess_[static_cast<std::size_t>(j)];
      if (wrong_sign(j)) {
        g = 0;
        changed = true;
      } else if (g == 0 && has_u_[j] != 0.0 && z_[j] > ub_[j] + settings_.eps_abs) {
        g = 1;
        changed = true;
      } else if (g == 0 && has_l_[j] != 0.0 && z_[j] < lb_[j] - settings_.eps_abs) {
        g = -1;
        changed = true;
      }
    }
    if (!changed) break;
  }
  keep_iterate(true);
  restore_products();
  box_residuals();
  return false;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::newton_step() {
  // LQ gradient: r_d + (r_cl + λ_l r_pl) / t_l − (r_cu + λ_u r_pu) / t_u.
  // (Whole-vector expressions: the q_0 entries have no bounds, r_p = r_c = 0 there, so the
  // gradient is r_d and the box steps are 0.)
  grad_.array() = r_d_.array() + (rc_l_.array() + lam_l_.array() * r_pl_.array()) * inv_tl_.array() -
                  (rc_u_.array() + lam_u_.array() * r_pu_.array()) * inv_tu_.array();
  if (sqrt_) {
    lq_solve_sqrt();
  } else {
    lq_solve_classic();
  }
  // Slack and multiplier steps.
  dt_l_.array() = has_l_.array() * (dz_.array() + r_pl_.array());
  dt_u_.array() = has_u_.array() * (r_pu_.array() - dz_.array());
  dlam_l_.array() = -(rc_l_.array() + lam_l_.array() * dt_l_.array()) * inv_tl_.array();
  dlam_u_.array() = -(rc_u_.array() + lam_u_.array() * dt_u_.array()) * inv_tu_.array();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::lq_solve_sqrt() {
  using detail::Store;
  const Idx nx = nx_, nu = nu_, nw = nu_ + nx_;
  const int N = N_;
  // Backward sweep: p_N = g_N; w = P_{k+1} b_k + p_{k+1} (b_k = −r_e,k+1, P = L_x L_xᵀ);
  // l = [g_u; g_q] + [B A]ᵀ w; ℓ_u = L_u⁻¹ l_u (kept in dz's u_k); p_k = l_q − L_xu ℓ_u.
  if (!pr_valid_) {
    for (int k = N - 1; k >= 0; --k) {
      const Idx ldl = stage_[k + 1].W.outerStride();
      const double* Ln = &stage_[k + 1].W(nu, nu);
      detail::trmv_lt<Store::assign>(nx, Ln, ldl, &r_e_[xi(k + 1)], w2_.data());
      detail::trmv_ln<Store::assign>(nx, Ln, ldl, w2_.data(), &pr_[xi(k + 1)]);
    }
    pr_valid_ = true;
  }
  xs(p_, N) = xs(grad_, N);
  for (int k = N - 1; k >= 0; --k) {
    const Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride();
    w_ = xs(p_, k + 1) - xs(pr_, k + 1);
    // l = [g_u; g_q] + [B A]ᵀ w straight into dz's u_k and p_k (no stage-vector copies).
    double* lu = &dz_[ui(k)];
    double* p = &p_[xi(k)];
    for (Idx i = 0; i < nu; ++i) lu[i] = grad_[ui(k) + i];
    for (Idx i = 0; i < nx; ++i) p[i] = grad_[xi(k) + i];
    detail::gemv_n<Store::add>(nu, nx, s.BAt.data(), nw, w_.data(), lu);
    detail::gemv_n<Store::add>(nx, nx, s.BAt.data() + nu, nw, w_.data(), p);
    detail::trsv_ln(nu, s.W.data(), ldw, lu, s.W_inv.data());   // ℓ_u = L_u⁻¹ l_u
    detail::gemv_n<Store::sub>(nx, nu, &s.W(nu, 0), ldw, lu, p);  // − L_xu ℓ_u
  }
  // Forward sweep: dq_0 = −r_e,0; du_k = −L_u⁻ᵀ (L_xuᵀ dq_k + ℓ_u); dq_{k+1} = A dq_k + B du_k − r_e,k+1.
  dz_.head(nx) = -r_e_.head(nx);
  for (int k = 0; k < N; ++k) {
    const Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride();
    double* du = &dz_[ui(k)];  // holds ℓ_u from the backward sweep
    detail::gemv_t<Store::add>(nx, nu, &s.W(nu, 0), ldw, &dz_[xi(k)], du);
    detail::trsv_lt(nu, s.W.data(), ldw, du, s.W_inv.data());
    for (Idx i = 0; i < nu; ++i) du[i] = -du[i];
    auto dq = xs(dz_, k + 1);
    dq = -xs(r_e_, k + 1);
    lw_.head(nu) = us(dz_, k);
    lw_.tail(nx) = xs(dz_, k);
    detail::gemv_t<Store::add>(nw, nx, s.BAt.data(), nw, lw_.data(), dq.data());  // + [B A] [du; dq]
  }
  // dπ_k = −(P_k dq_k + p_k): P_k = L_x L_xᵀ (k ≥ 1), P_0 = W_xx − L_xu L_xuᵀ.
  for (int k = 0; k <= N; ++k) {
    const Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride();
    auto d = xs(dpi_, k);
    d = -xs(p_, k);
    if (k >= 1) {
      detail::trmv_lt<Store::assign>(nx, &s.W(nu, nu), ldw, &dz_[xi(k)], w2_.data());
      detail::trmv_ln<Store::sub>(nx, &s.W(nu, nu), ldw, w2_.data(), d.data());
    } else {
      const auto Lx = s.W.template bottomRightCorner<NX, NX>(nx, nx);
      d.noalias() -= Lx.template selfadjointView<Eigen::Lower>() * xs(dz_, k);
      detail::gemv_t<Store::assign>(nx, nu, &s.W(nu, 0), ldw, &dz_[xi(k)], vu_.data());
      detail::gemv_n<Store::add>(nx, nu, &s.W(nu, 0), ldw, vu_.data(), d.data());
    }
  }
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::lq_solve_classic() {
  const int nx = nx_, N = N_;
  // Backward sweep: p_N = g_N; w = P_{k+1} b_k + p_{k+1} with b_k = −r_e,k+1;
  // h_u = g_u + B_kᵀ w; p_k = g_x + A_kᵀ w − K_kᵀ h_u; the input feedforward H_k⁻¹ h_u goes to dz.
  xs(p_, N) = xs(grad_, N);
  for (int k = N - 1; k >= 0; --k) {
    const Stage& s = stage_[k];
    w_ = xs(p_, k + 1);
    w_.noalias() -= mul(stage_[k + 1].P, xs(r_e_, k + 1));
    hu_ = us(grad_, k);
    hu_.noalias() += mul(s.B.transpose(), w_);
    auto p = xs(p_, k);
    p = xs(grad_, k);
    p.noalias() += mul(s.A.transpose(), w_);
    p.noalias() -= mul(s.K.transpose(), hu_);
    s.H.solveInPlace(hu_);
    us(dz_, k) = hu_;
  }
  // Forward sweep: dq_0 = −r_e,0; du_k = −K_k dq_k − H_k⁻¹ h_u; dq_{k+1} = A_k dq_k + B_k du_k − r_e,k+1.
  dz_.head(nx) = -r_e_.head(nx);
  for (int k = 0; k < N; ++k) {
    const Stage& s = stage_[k];
    auto du = us(dz_, k);
    vu_ = -du;
    vu_.noalias() -= mul(s.K, xs(dz_, k));
    du = vu_;
    auto dq = xs(dz_, k + 1);
    dq = -xs(r_e_, k + 1);
    dq.noalias() += mul(s.A, xs(dz_, k));
    dq.noalias() += mul(s.B, du);
  }
  // dπ_k = −(P_k dq_k + p_k).
  for (int k = 0; k <= N; ++k) {
    auto d = xs(dpi_, k);
    d = -xs(p_, k);
    d.noalias() -= mul(stage_[k].P, xs(dz_, k));
  }
}

template <int NX, int NU, int MaxX, int MaxU>
double RiccatiSolver<NX, NU, MaxX, MaxU>::max_step(double cap) const {
  // The largest α ≤ cap with t + α dt ≥ 0 and λ + α dλ ≥ 0 is 1 / max(1 / cap, −dt / t, −dλ / λ):
  // a max-reduction of products with the inverses factor() keeps (no division per component).
  const double r = (-(dt_l_.array() * inv_tl_.array()))
                       .max(-(dt_u_.array() * inv_tu_.array()))
                       .max(-(dlam_l_.array() * inv_ll_.array()))
                       .max(-(dlam_u_.array() * inv_lu_.array()))
                       .maxCoeff();
  return 1.0 / std::max(r, 1.0 / cap);
}

template <int NX, int NU, int MaxX, int MaxU>
double RiccatiSolver<NX, NU, MaxX, MaxU>::complementarity_at(double alpha) const {
  return ((lam_l_.array() + alpha * dlam_l_.array()) * (t_l_.array() + alpha * dt_l_.array()) +
          (lam_u_.array() + alpha * dlam_u_.array()) * (t_u_.array() + alpha * dt_u_.array()))
      .sum();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::record_iteration(int iteration, double alpha) {
  IterationRecord r;
  r.iteration = iteration;
  r.primal_residual = std::max(norm_e_, norm_p_);
  r.dual_residual = norm_d_;
  r.gap = gap_;
  r.mu = mu_;
  r.step = alpha;
  record(r);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::finish(SolveStatus status, int iterations) {
  result_.x = z_;
  result_.y.head(ne_) = pi_;
  for (int j = nx_; j < n_; ++j) result_.y[ne_ + (j - nx_)] = lam_u_[j] - lam_l_[j];
  result_.objective = objective_;
  // ‖A x − Π_[l,u](A x)‖∞: dynamics residual and box violation.
  double viol = norm_e_;
  for (int j = nx_; j < n_; ++j) {
    if (has_l_[j] != 0.0) viol = std::max(viol, lb_[j] - z_[j]);
    if (has_u_[j] != 0.0) viol = std::max(viol, z_[j] - ub_[j]);
  }
  result_.primal_residual = viol;
  result_.dual_residual = norm_d_;
  clear_certificates();
  if (status == SolveStatus::primal_infeasible && norm_y_ > 0.0) {
    result_.primal_infeasibility_certificate = result_.y / norm_y_;
  }
  info_riccati_.square_root = sqrt_;
  info_riccati_.mu = mu_;
  end_solve(status, iterations);
}

template <int NX, int NU, int MaxX, int MaxU>
const QpResult& RiccatiSolver<NX, NU, MaxX, MaxU>::solve() {
  info_riccati_ = RiccatiInfo{};
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);

  initialize();
  const double tau0 = settings_.step_fraction;
  SolveStatus status = SolveStatus::unsolved;
  int iter = 0, polish_attempts = 0;
  double alpha = IterationRecord::kNone;  // of the last step
  for (;;) {
    compute_residuals();
    if (recording()) record_iteration(iter, alpha);
    if (converged()) {
      status = SolveStatus::solved;
      break;
    }
    if (!std::isfinite(norm_d_ + norm_e_ + norm_p_ + mu_) || norm_y_ > kDivergence ||
        z_.lpNorm<Eigen::Infinity>() > kDivergence) {
      // Numerical breakdown: the iterate is not trustworthy.
      status = primal_infeasible() ? SolveStatus::primal_infeasible : SolveStatus::max_iterations;
      break;
    }
    if (primal_infeasible()) {
      status = SolveStatus::primal_infeasible;
      break;
    }
    // Polishing once the active-set guess (Tapia indicator against the previous iterate, kept
    // in keep_*) repeats from one iteration to the next.
    if (settings_.polish && n_constraints_ > 0 && polish_attempts < kPolishMaxAttempts) {
      bool same = iter >= 1, tried = polish_attempts > 0;
      for (int j = nx_; j < n_; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        // Tapia indicator: on an active side the slack falls faster than the multiplier.
        const bool tu = iter >= 1 && t_u_[j] * keep_lu_[j] < lam_u_[j] * keep_tu_[j];
        const bool tl = iter >= 1 && t_l_[j] * keep_ll_[j] < lam_l_[j] * keep_tl_[j];
        const signed char g = (has_u_[j] != 0.0 && tu) ? 1 : ((has_l_[j] != 0.0 && tl) ? -1 : 0);
        same = same && g == last_guess_[uj];
        tried = tried && g == tried_guess_[uj];
        guess_[uj] = g;
        last_guess_[uj] = g;
      }
      // Also once μ is near the termination test's complementarity, without waiting for the
      // guess to repeat (random class nx 10 / 20 / 40: −10 / −3 / −1 % per solve, iterations
      // −1; Table II ±3 %).
      const bool near = iter >= 1 && mu_ < kPolishNearMu * settings_.eps_abs;
      if ((same || near) && !tried) {
        ++polish_attempts;
        info_riccati_.polish_attempts = polish_attempts;
        tried_guess_ = guess_;
        if (polish()) {
          info_riccati_.polished = true;
          mark("polished");
          status = SolveStatus::solved;
          break;
        }
        mark("polish");
      }
    }
    if (iter >= settings_.max_iter) {
      status = SolveStatus::max_iterations;
      break;
    }
    if (time_limit_reached(settings_.time_limit)) {
      status = SolveStatus::time_limit;
      break;
    }
    if (!factor()) {
      // The weights were checked positive semidefinite at setup, so a failed first
      // factorization means the reduced Hessian is singular (PSD weights without enough
      // curvature); later it is a numerical breakdown near the boundary: keep that iterate.
      status = iter == 0 ? SolveStatus::non_convex : SolveStatus::max_iterations;
      break;
    }
    alpha = 1.0;
    // Fraction to the boundary, tending to 1 as μ → 0 for fast final convergence, but never
    // closer than kMinBoundaryGap (slacks must not collapse to zero).
    const double tau = std::min(std::max(tau0, 1.0 - mu_), 1.0 - kMinBoundaryGap);
    if (n_constraints_ > 0) {
      // Predictor (affine scaling, σ = 0).
      rc_l_.array() = lam_l_.array() * t_l_.array();
      rc_u_.array() = lam_u_.array() * t_u_.array();
      newton_step();
      const double a_aff = max_step(1.0);
      const double mu_aff = std::max(complementarity_at(a_aff) / n_constraints_, 0.0);
      const double ratio = mu_ > 0.0 ? std::min(mu_aff / mu_, 1.0) : 0.0;
      // Centring target σμ, σ = (μ_aff / μ)³, but not below a tenth of the complementarity
      // the termination test asks for: overshooting to μ ≈ 1e-14 only collapses the active
      // slacks and makes D = λ / t too large for the factorization.
      const double mu_floor = 0.1 * std::min(settings_.eps_abs * std::max(1.0, lam_max_),
                                             settings_.eps_gap * std::max(1.0, std::abs(objective_)) / n_constraints_);
      const double sigma_mu = std::max(ratio * ratio * ratio * mu_, std::min(mu_floor, mu_));
      dt_l_aff_.swap(dt_l_);
      dt_u_aff_.swap(dt_u_);
      dlam_l_aff_.swap(dlam_l_);
      dlam_u_aff_.swap(dlam_u_);
      // Corrector: r_c = λ t + dλ_aff dt_aff − σμ on the finite sides.
      rc_l_.array() = lam_l_.array() * t_l_.array() + dlam_l_aff_.array() * dt_l_aff_.array() - has_l_.array() * sigma_mu;
      rc_u_.array() = lam_u_.array() * t_u_.array() + dlam_u_aff_.array() * dt_u_aff_.array() - has_u_.array() * sigma_mu;
      newton_step();
      alpha = std::min(1.0, tau * max_step(std::numeric_limits<double>::infinity()));
      // Safeguard: when the second-order term spoils the corrector (complementarity does not
      // fall along it), take the plain centred step r_c = λ t − σμ instead.
      if (complementarity_at(alpha) >= gap_) {
        rc_l_.array() = lam_l_.array() * t_l_.array() - has_l_.array() * sigma_mu;
        rc_u_.array() = lam_u_.array() * t_u_.array() - has_u_.array() * sigma_mu;
        newton_step();
        alpha = std::min(1.0, tau * max_step(std::numeric_limits<double>::infinity()));
      }
    } else {
      rc_l_.setZero();
      rc_u_.setZero();
      newton_step();
    }
    // The previous iterate, for the Tapia indicator (only while a polishing attempt may come).
    if (settings_.polish && polish_attempts < kPolishMaxAttempts) keep_iterate(false);
    z_ += alpha * dz_;
    pi_ += alpha * dpi_;
    t_l_ += alpha * dt_l_;
    t_u_ += alpha * dt_u_;
    lam_l_ += alpha * dlam_l_;
    lam_u_ += alpha * dlam_u_;
    ++iter;
  }
  finish(status, iter);
  return result_;
}

}  // namespace

std::vector<std::string> RiccatiSettings::validate() const {
  detail::SettingsCheck c("riccati");
  c.positive("eps_abs", eps_abs);
  c.non_negative("eps_rel", eps_rel);
  c.positive("eps_gap", eps_gap);
  c.at_least("max_iter", max_iter, 1);
  c.require(time_limit >= 0.0 && std::isfinite(time_limit), "time_limit", "must be >= 0 (0 = none)", time_limit);
  c.require(step_fraction > 0.0 && step_fraction < 1.0, "step_fraction", "must be in (0, 1)", step_fraction);
  c.positive("mu0", mu0);
  c.positive("warm_push", warm_push);
  c.positive("eps_prim_inf", eps_prim_inf);
  return std::move(c).messages();
}

std::unique_ptr<QpSolver> make_riccati_solver(const MpcProblem& problem, const RiccatiSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  const SparseLayout layout{problem.nx(), problem.nu(), problem.horizon};
  if (layout.nx < 1) throw InputError("model.A", "need at least one state");
  if (layout.nu < 1) throw InputError("model.B", "need at least one input");
  if (layout.N < 1) throw InputError("controller.horizon", "must be >= 1, got " + std::to_string(layout.N));
  // Compile-time stage sizes of the shipped robots (Tumbller 4/1, quadrotor 8/3) let Eigen unroll
  // the stage kernels; other sizes up to kMaxStageSize use stack-sized blocks, larger ones heap
  // blocks sized here.
  constexpr int D = Eigen::Dynamic;
  if (layout.nx == 4 && layout.nu == 1) return std::make_unique<RiccatiSolver<4, 1, 4, 1>>(layout, settings);
  if (layout.nx == 8 && layout.nu == 3) return std::make_unique<RiccatiSolver<8, 3, 8, 3>>(layout, settings);
  if (layout.nx <= kMaxStageSize && layout.nu <= kMaxStageSize) {
    return std::make_unique<RiccatiSolver<D, D, kMaxStageSize, kMaxStageSize>>(layout, settings);
  }
  return std::make_unique<RiccatiSolver<D, D, D, D>>(layout, settings);
}

}  // namespace mpc
