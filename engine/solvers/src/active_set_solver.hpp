#pragma once
// The active-set solver (mpc/solvers/active_set.hpp, which describes the method), shared by its
// sources: active_set.cpp (setup, updates, warm start, the result in the sparse layout, the
// settings) and active_set_iteration.cpp (the dual active-set iteration on the condensed QP and
// its working-set factorization updates). Internal to the solvers room.
#include <limits>
#include <vector>

#include "mpc/qp/condensed.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/active_set.hpp"
#include "solver_base.hpp"

namespace mpc::detail::active_set {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDependency = 1e-12;  ///< ‖d₂‖² ≤ this · ‖d‖²: normal in the span of W

inline bool finite_lower(double v) { return v > -kInfinity; }
inline bool finite_upper(double v) { return v < kInfinity; }

class ActiveSetSolver final : public SolverBase {
 public:
  ActiveSetSolver(const MpcProblem& problem, const ActiveSetSettings& settings)
      : SolverBase(ActiveSetInfo{}, settings.max_iter + 1), settings_(settings), cqp_(problem) {
    const QpBuilder builder(cqp_.problem());
    expected_P_ = builder.qp().P;
    expected_A_ = builder.qp().A;
    allocate();
  }

  const char* name() const override { return "active-set"; }
  SolveStatus setup(const Qp& qp) override;
  void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) override {
    q_valid_ = all_qp_finite(q) && cqp_.update_linear(q);
    if (q_valid_) qs_ = q;
  }
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) override {
    bounds_valid_ = all_bounds_ok(l, u) && cqp_.update_bounds_from_sparse(l, u);
    if (bounds_valid_) {
      ls_ = l;
      us_ = u;
    }
  }
  bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) override;
  void warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const QpResult& solve() override;

 private:
  void allocate();
  bool factor();  // Cholesky of H, J0 = L⁻ᵀ; false if H is indefinite
  void reset_working_set();
  double lower(int c) const { return c < nv_ ? cqp_.lbU()(c) : cqp_.lbA()(c - nv_); }
  double upper(int c) const { return c < nv_ ? cqp_.ubU()(c) : cqp_.ubA()(c - nv_); }
  double value(int c) const { return c < nv_ ? x_(c) : Gx_(c - nv_); }
  bool is_equality(int c) const { return lower(c) == upper(c); }
  /// b of the one-sided form n = σ a: σ lb for the lower side (σ = +1), −ub for the upper.
  double rhs(int c, int side) const { return side > 0 ? lower(c) : -upper(c); }
  void compute_d(int c, int side);  // d = Jᵀ n
  /// Appends c to W; uses d_ = Jᵀ n_c and, when have_z, z_ = J₂ d₂ for the current J.
  void add_constraint(int c, int side, double multiplier, bool have_z);
  void drop_constraint(int pos);
  void compute_eqp();                               // x, u from (J, R, W)
  void compute_multipliers();                       // u (and t₁ = R⁻ᵀ b_W) from w = Jᵀ g
  void compute_gx();                                // Gx = G x (structured), sets gx_current_
  int most_violated(int& side, double& violation);  // −1 if none beyond tolerance
  SolveStatus iterate(int& changes);
  /// The iteration record of a working-set change: the violation of the constraint being added
  /// (NaN for a drop before the iteration), the step t and the working set after it.
  void record_change(int changes, double violation, double step, const char* event);
  void finish(SolveStatus status, int changes);
  void recover_dual(bool homogeneous);  // sparse y (or certificate) from condensed u

  ActiveSetSettings settings_;
  ActiveSetInfo& info_as_ = std::get<ActiveSetInfo>(info_);
  CondensedQp cqp_;
  SparseMatrix expected_P_, expected_A_;
  int nv_ = 0, mg_ = 0;            // condensed variables, general rows
  bool have_set_ = false;          // W and (J, R) are valid to hot start from
  bool warm_set_pending_ = false;  // warm_start() set W: start from it even without hot_start

  Eigen::MatrixXd Gt_;               // n x mg, Gᵀ (columns are the general normals)
  Eigen::VectorXd g_inv_norm_;       // mg, 1 / ‖G_i‖₂ (0 for a zero row)
  std::vector<int> g_len_;           // mg, G_i is zero beyond its first g_len_ entries (k nu for stage k)
  std::vector<int> g_state_;         // mg, index of G_i's state component in [q_1..q_N]
  bool g_by_dynamics_ = false;       // G x by the state recursion (cheaper than the stored rows)
  Eigen::MatrixXd At_, Bt_;          // Aᵀ (nx x nx), Bᵀ (nu x nx)
  Eigen::VectorXd sim_;              // N nx, [q_1..q_N] of the recursion
  Eigen::VectorXd rot_c_, rot_s_;    // n, Givens coefficients of one add or drop
  Eigen::MatrixXd J0_;               // n x n, L⁻ᵀ (upper triangular)
  Eigen::MatrixXd J_;                // n x n
  Eigen::MatrixXd R_;                // n x n, leading q x q upper triangle used
  std::vector<int> active_;          // n, constraint id per position
  std::vector<signed char> side_;    // n, +1 lower side, −1 upper side
  std::vector<signed char> in_set_;  // n + mg, side if in W, else 0
  int nact_ = 0;
  Eigen::VectorXd u_;                           // n, multipliers of W (≥ 0 on inequalities)
  Eigen::VectorXd x_, w_, t_, d_, z_, r_, Gx_;  // n, n, n, n, n, n, mg
  Eigen::VectorXd qs_;                          // n_sparse, sparse linear cost (for y and the objective)
  Eigen::VectorXd ls_, us_;                     // m_sparse, the last valid sparse bounds
  Eigen::VectorXd lam_, wq_, tmp_, res_;        // nx, nx, max(nx, nu), nu
  bool gx_current_ = false;                     // Gx_ = G x_ for the current x_
  bool certificate_set_ = true;                 // the certificate vector holds nonzeros
  // Certificate data of the last infeasibility: p, its side, r (dual step).
  int infeasible_p_ = -1, infeasible_side_ = 0;
  bool infeasible_alone_ = false;  // p's normal is zero: the certificate is p's row alone
};

}  // namespace mpc::detail::active_set
