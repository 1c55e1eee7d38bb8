#include "mpc/solvers/active_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mpc/common/error.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/linalg/dense_mv.hpp"
#include "solver_base.hpp"

namespace mpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDependency = 1e-12;  ///< ‖d₂‖² ≤ this · ‖d‖²: normal in the span of W

bool finite_lower(double v) { return v > -kInfinity; }
bool finite_upper(double v) { return v < kInfinity; }

using detail::mv;

/// Givens rotation [c s; −s c] with [c s; −s c] [a; b] = [ρ; 0], ρ = hypot(a, b) ≥ 0.
void givens(double a, double b, double& c, double& s, double& rho) {
  if (b == 0.0) {
    c = a >= 0.0 ? 1.0 : -1.0;
    s = 0.0;
    rho = std::abs(a);
    return;
  }
  rho = std::sqrt(a * a + b * b);  // |a|, |b| ≪ 1e150 here: no scaling needed
  const double inv = 1.0 / rho;
  c = a * inv;
  s = b * inv;
}

/// Same values and pattern (up to explicit zeros) within a relative tolerance.
bool same_matrix(const SparseMatrix& X, const SparseMatrix& Y) {
  if (X.rows() != Y.rows() || X.cols() != Y.cols()) return false;
  const SparseMatrix D = X - Y;
  double scale = 1.0;
  for (int k = 0; k < Y.nonZeros(); ++k) scale = std::max(scale, std::abs(Y.valuePtr()[k]));
  for (int k = 0; k < D.nonZeros(); ++k)
    if (!(std::abs(D.valuePtr()[k]) <= 1e-12 * scale)) return false;
  return true;
}

class ActiveSetSolver final : public detail::SolverBase {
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
    q_valid_ = cqp_.update_linear(q);
    if (q_valid_) qs_ = q;
  }
  void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) override {
    bounds_valid_ = cqp_.update_bounds_from_sparse(l, u);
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
  void compute_d(int c, int side);           // d = Jᵀ n
  /// Appends c to W; uses d_ = Jᵀ n_c and, when have_z, z_ = J₂ d₂ for the current J.
  void add_constraint(int c, int side, double multiplier, bool have_z);
  void drop_constraint(int pos);
  void compute_eqp();                        // x, u from (J, R, W)
  void compute_multipliers();                // u (and t₁ = R⁻ᵀ b_W) from w = Jᵀ g
  void compute_gx();                         // Gx = G x (structured), sets gx_current_
  int most_violated(int& side, double& violation);  // −1 if none beyond tolerance
  SolveStatus iterate(int& changes);
  /// The iteration record of a working-set change: the violation of the constraint being added
  /// (NaN for a drop before the iteration), the step t and the working set after it.
  void record_change(int changes, double violation, double step, const char* event);
  void finish(SolveStatus status, int changes);
  void recover_dual(bool homogeneous);       // sparse y (or certificate) from condensed u

  ActiveSetSettings settings_;
  ActiveSetInfo& info_as_ = std::get<ActiveSetInfo>(info_);
  CondensedQp cqp_;
  SparseMatrix expected_P_, expected_A_;
  int nv_ = 0, mg_ = 0;  // condensed variables, general rows
  bool have_set_ = false;  // W and (J, R) are valid to hot start from
  bool warm_set_pending_ = false;  // warm_start() set W: start from it even without hot_start

  Eigen::MatrixXd Gt_;       // n x mg, Gᵀ (columns are the general normals)
  Eigen::VectorXd g_inv_norm_;  // mg, 1 / ‖G_i‖₂ (0 for a zero row)
  std::vector<int> g_len_;   // mg, G_i is zero beyond its first g_len_ entries (k nu for stage k)
  std::vector<int> g_state_; // mg, index of G_i's state component in [q_1..q_N]
  bool g_by_dynamics_ = false;  // G x by the state recursion (cheaper than the stored rows)
  Eigen::MatrixXd At_, Bt_;  // Aᵀ (nx x nx), Bᵀ (nu x nx)
  Eigen::VectorXd sim_;      // N nx, [q_1..q_N] of the recursion
  Eigen::VectorXd rot_c_, rot_s_;  // n, Givens coefficients of one add or drop
  Eigen::MatrixXd J0_;       // n x n, L⁻ᵀ (upper triangular)
  Eigen::MatrixXd J_;        // n x n
  Eigen::MatrixXd R_;        // n x n, leading q x q upper triangle used
  std::vector<int> active_;  // n, constraint id per position
  std::vector<signed char> side_;  // n, +1 lower side, −1 upper side
  std::vector<signed char> in_set_;  // n + mg, side if in W, else 0
  int nact_ = 0;
  Eigen::VectorXd u_;        // n, multipliers of W (≥ 0 on inequalities)
  Eigen::VectorXd x_, w_, t_, d_, z_, r_, Gx_;  // n, n, n, n, n, n, mg
  Eigen::VectorXd qs_;       // n_sparse, sparse linear cost (for y and the objective)
  Eigen::VectorXd ls_, us_;  // m_sparse, the last valid sparse bounds
  Eigen::VectorXd lam_, wq_, tmp_, res_;  // nx, nx, max(nx, nu), nu
  bool gx_current_ = false;      // Gx_ = G x_ for the current x_
  bool certificate_set_ = true;  // the certificate vector holds nonzeros
  // Certificate data of the last infeasibility: p, its side, r (dual step).
  int infeasible_p_ = -1, infeasible_side_ = 0;
  bool infeasible_alone_ = false;  // p's normal is zero: the certificate is p's row alone
};

void ActiveSetSolver::allocate() {
  nv_ = cqp_.num_variables();
  mg_ = cqp_.num_general();
  const SparseLayout& L = cqp_.layout();
  Gt_ = cqp_.G().transpose();
  g_inv_norm_.resize(mg_);
  for (int i = 0; i < mg_; ++i) {
    const double norm = Gt_.col(i).norm();
    g_inv_norm_(i) = norm > 0.0 ? 1.0 / norm : 0.0;
  }
  // Row r of G is the state row (k, i) of Γ: nonzero only in its first k nu columns.
  g_len_.assign(static_cast<std::size_t>(mg_), 0);
  g_state_.assign(static_cast<std::size_t>(mg_), 0);
  for (int r = 0; r < mg_; ++r) {
    const int srow = cqp_.general_rows()[static_cast<std::size_t>(r)] - L.state_bound_row(1);  // (k-1) nx + i
    g_state_[static_cast<std::size_t>(r)] = srow;
    g_len_[static_cast<std::size_t>(r)] = (srow / L.nx + 1) * L.nu;
  }
  At_ = cqp_.A().transpose();
  Bt_ = cqp_.B().transpose();
  sim_.resize(L.N * L.nx);
  rot_c_.resize(nv_);
  rot_s_.resize(nv_);
  {
    // Multiply–adds of one G x: the recursion N (nx² + nx nu) against the stored rows' prefixes.
    double dense = 0.0;
    for (const int len : g_len_) dense += len;
    const double rec = static_cast<double>(L.N) * (L.nx * L.nx + L.nx * L.nu);
    g_by_dynamics_ = rec < dense;
  }
  J0_.resize(nv_, nv_);
  J_.resize(nv_, nv_);
  R_ = Eigen::MatrixXd::Zero(nv_, nv_);
  active_.assign(static_cast<std::size_t>(nv_), -1);
  side_.assign(static_cast<std::size_t>(nv_), 0);
  in_set_.assign(static_cast<std::size_t>(nv_ + mg_), 0);
  nact_ = 0;
  u_ = Eigen::VectorXd::Zero(nv_);
  x_ = Eigen::VectorXd::Zero(nv_);
  w_.resize(nv_);
  t_.resize(nv_);
  d_.resize(nv_);
  z_.resize(nv_);
  r_.resize(nv_);
  Gx_ = Eigen::VectorXd::Zero(mg_);
  gx_current_ = false;
  qs_ = Eigen::VectorXd::Zero(L.n());
  ls_ = Eigen::VectorXd::Zero(L.m());
  us_ = Eigen::VectorXd::Zero(L.m());
  lam_.resize(L.nx);
  wq_.resize(L.nx);
  tmp_.resize(std::max(L.nx, L.nu));
  res_.resize(L.nu);
  result_.x = Eigen::VectorXd::Zero(L.n());
  result_.y = Eigen::VectorXd::Zero(L.m());
  result_.primal_infeasibility_certificate = Eigen::VectorXd::Zero(L.m());
  result_.dual_infeasibility_certificate = Eigen::VectorXd::Zero(L.n());
}

bool ActiveSetSolver::factor() {
  Eigen::MatrixXd H = cqp_.H();
  info_as_.regularization = 0.0;
  Eigen::LLT<Eigen::MatrixXd> llt(H);
  bool ok = llt.info() == Eigen::Success;
  if (ok) {
    const Eigen::MatrixXd& Lm = llt.matrixLLT();
    const double max_h = H.diagonal().maxCoeff();
    for (int i = 0; i < nv_; ++i) ok = ok && Lm(i, i) * Lm(i, i) > 1e-12 * max_h;
  }
  if (!ok) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, Eigen::EigenvaluesOnly);
    const double lmin = eig.eigenvalues().minCoeff(), lmax = std::max(1.0, eig.eigenvalues().maxCoeff());
    if (lmin < -1e-9 * lmax) return false;
    info_as_.regularization = 1e-10 * lmax;
    H.diagonal().array() += info_as_.regularization;
    llt.compute(H);
    if (llt.info() != Eigen::Success) return false;
  }
  const Eigen::MatrixXd Linv = llt.matrixL().solve(Eigen::MatrixXd::Identity(nv_, nv_));
  J0_ = Linv.transpose();
  return true;
}

SolveStatus ActiveSetSolver::setup(const Qp& qp) {
  have_set_ = false;
  warm_set_pending_ = false;
  const SparseLayout& L = cqp_.layout();
  if (!begin_setup(qp, L.n(), L.m())) return setup_status_;
  if (qp.n() != L.n() || qp.m() != L.m() || !settings_.validate().empty() || !same_matrix(qp.P, expected_P_) ||
      !same_matrix(qp.A, expected_A_)) {
    return end_setup(SolveStatus::invalid_input);
  }
  if (!factor()) return end_setup(SolveStatus::non_convex);
  update_q(qp.q);
  update_bounds(qp.l, qp.u);
  end_setup(SolveStatus::unsolved);
  reset_working_set();
  return setup_status_;
}

bool ActiveSetSolver::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  // Read Q, QN, R and the model's A, B back from the sparse-layout matrices; accept them only
  // if the QP they make is exactly the one given (same layout, stage-invariant blocks).
  const SparseLayout& L = cqp_.layout();
  if (P_upper.rows() != L.n() || P_upper.cols() != L.n() || A.rows() != L.m() || A.cols() != L.n()) return false;
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(P_upper);
  const Eigen::MatrixXd P = Pu.selfadjointView<Eigen::Upper>();
  const Eigen::MatrixXd Ad = Eigen::MatrixXd(A);
  MpcProblem p = cqp_.problem();
  p.Q = P.block(L.state(0), L.state(0), L.nx, L.nx);
  p.QN = P.block(L.state(L.N), L.state(L.N), L.nx, L.nx);
  p.R = P.block(L.input(0), L.input(0), L.nu, L.nu);
  p.model.A = -Ad.block(L.nx, L.state(0), L.nx, L.nx);
  p.model.B = -Ad.block(L.nx, L.input(0), L.nx, L.nu);
  try {
    const QpBuilder builder(p);
    if (!same_matrix(P_upper, builder.qp().P) || !same_matrix(A, builder.qp().A)) return false;
    CondensedQp fresh(p);
    // Keep the current step data (linear cost, x̂, offsets and bounds).
    fresh.update_linear(qs_);
    fresh.update_bounds_from_sparse(ls_, us_);
    cqp_ = std::move(fresh);
  } catch (const InputError&) {
    return false;
  }
  expected_P_ = P_upper;
  expected_A_ = A;
  const Eigen::VectorXd qs = qs_, ls = ls_, us = us_;
  allocate();
  qs_ = qs;
  ls_ = ls;
  us_ = us;
  setup_status_ = factor() ? SolveStatus::unsolved : SolveStatus::non_convex;
  have_set_ = false;
  reset_working_set();
  return true;
}

void ActiveSetSolver::reset_working_set() {
  for (int j = 0; j < nact_; ++j) in_set_[static_cast<std::size_t>(active_[static_cast<std::size_t>(j)])] = 0;
  nact_ = 0;
  J_ = J0_;
  have_set_ = true;
}

void ActiveSetSolver::warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) {
  // The working set is guessed from the signs of y on the bound rows (x is implied by it);
  // constraints whose normals depend on earlier ones are skipped.
  (void)x;
  if (!ready() || y.size() != cqp_.layout().m()) return;
  reset_working_set();
  const SparseLayout& L = cqp_.layout();
  for (int c = 0; c < nv_ + mg_ && nact_ < nv_; ++c) {
    const int row = c < nv_ ? L.input_bound_row(0) + c : cqp_.general_rows()[static_cast<std::size_t>(c - nv_)];
    const double yi = y(row);
    if (yi == 0.0) continue;
    const int side = yi > 0 ? -1 : +1;
    if (side > 0 ? !finite_lower(lower(c)) : !finite_upper(upper(c))) continue;
    compute_d(c, side);
    const double zn = d_.tail(nv_ - nact_).squaredNorm();
    if (zn <= kDependency * d_.squaredNorm()) continue;
    add_constraint(c, side, 0.0, false);
  }
  warm_set_pending_ = true;
}

void ActiveSetSolver::compute_d(int c, int side) {
  if (c < nv_) {
    d_ = J_.row(c).transpose();
  } else {
    const int len = g_len_[static_cast<std::size_t>(c - nv_)];
    d_.noalias() = J_.topRows(len).transpose() * Gt_.col(c - nv_).head(len);
  }
  if (side < 0) d_ = -d_;
}

// Without AVX, GCC notes that four-double vectors are passed and returned in memory (-Wpsabi);
// the functions that take or return them have internal linkage: no call crosses an ABI boundary.
#pragma GCC diagnostic ignored "-Wpsabi"
// Four doubles (one AVX2 register; plain scalar code where the target has none).
typedef double Vec4 __attribute__((vector_size(32)));
inline Vec4 load4(const double* p) {
  Vec4 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(double* p, Vec4 v) { __builtin_memcpy(p, &v, sizeof v); }

/// Rows [k0, k0 + 4W) of rotate_columns_up, the moving column kept in W registers.
template <int W>
inline void rotate_up_block(double* __restrict J, int n, int k0, int lo, int hi, const double* __restrict c,
                            const double* __restrict s) {
  Vec4 carry[W];
  for (int w = 0; w < W; ++w) carry[w] = load4(J + static_cast<std::ptrdiff_t>(lo) * n + k0 + 4 * w);
  for (int j = lo; j < hi; ++j) {
    const double cj = c[j], sj = s[j];
    double* left = J + static_cast<std::ptrdiff_t>(j) * n + k0;
    const double* right = J + static_cast<std::ptrdiff_t>(j + 1) * n + k0;
    for (int w = 0; w < W; ++w) {
      const Vec4 a = carry[w], b = load4(right + 4 * w);
      store4(left + 4 * w, cj * a + sj * b);
      carry[w] = cj * b - sj * a;
    }
  }
  for (int w = 0; w < W; ++w) store4(J + static_cast<std::ptrdiff_t>(hi) * n + k0 + 4 * w, carry[w]);
}

/// Applies the rotations of columns (j, j+1) of J, j = lo, lo+1, .., hi−1 in that order,
/// [J_j J_{j+1}] ← [c_j J_j + s_j J_{j+1}, −s_j J_j + c_j J_{j+1}]. Row blocks are swept once,
/// so each element of columns lo..hi is read and written once.
void rotate_columns_up(double* __restrict J, int n, int lo, int hi, const double* __restrict c,
                       const double* __restrict s) {
  int k0 = 0;
  for (; k0 + 16 <= n; k0 += 16) rotate_up_block<4>(J, n, k0, lo, hi, c, s);
  for (; k0 + 4 <= n; k0 += 4) rotate_up_block<1>(J, n, k0, lo, hi, c, s);
  for (; k0 < n; ++k0) {
    double carry = J[static_cast<std::ptrdiff_t>(lo) * n + k0];
    for (int j = lo; j < hi; ++j) {
      const double a = carry, b = J[static_cast<std::ptrdiff_t>(j + 1) * n + k0];
      J[static_cast<std::ptrdiff_t>(j) * n + k0] = c[j] * a + s[j] * b;
      carry = c[j] * b - s[j] * a;
    }
    J[static_cast<std::ptrdiff_t>(hi) * n + k0] = carry;
  }
}

void ActiveSetSolver::add_constraint(int c, int side, double multiplier, bool have_z) {
  // One Householder reflection P = I − β v vᵀ maps d₂ = d(q..n−1) onto α e₀,
  //   α = −sign(d_q) ‖d₂‖,  v = d₂ − α e₀,  β = 1 / (‖d₂‖ (‖d₂‖ + |d_q|)),
  // and J₂ ← J₂ P = J₂ − w vᵀ with w = β J₂ v = β (z − α J_q), z = J₂ d₂ (the primal step
  // direction, already known in an iteration): one rank-1 pass over J₂. Column q is negated
  // when α < 0 so that R's diagonal stays positive.
  const int q = nact_;
  const int m = nv_ - q;
  if (!have_z) z_.noalias() = J_.rightCols(m) * d_.tail(m);
  const double dq = d_(q);
  const double norm2 = d_.tail(m).squaredNorm();
  const double norm = std::sqrt(norm2);
  double* J = J_.data();
  const std::ptrdiff_t ld = nv_;
  double* Jq = J + static_cast<std::ptrdiff_t>(q) * ld;
  if (m > 1 && norm2 > dq * dq) {  // d₂ has entries below d_q: reflect
    const double alpha = dq >= 0.0 ? -norm : norm;
    const double beta = 1.0 / (norm * (norm + std::abs(dq)));
    double* wq = t_.data();  // scratch (t_ is rebuilt by every compute_eqp)
    for (int k = 0; k < nv_; ++k) wq[k] = beta * (z_(k) - alpha * Jq[k]);
    const double* __restrict w = wq;
    const double v0 = dq - alpha;
    for (int k = 0; k < nv_; ++k) Jq[k] -= w[k] * v0;
    const double* v = d_.data();
    for (int i = q + 1; i < nv_; ++i) {
      const double vi = v[i];
      if (vi == 0.0) continue;
      double* __restrict col = J + static_cast<std::ptrdiff_t>(i) * ld;
      for (int k = 0; k < nv_; ++k) col[k] -= w[k] * vi;
    }
    if (alpha < 0.0)
      for (int k = 0; k < nv_; ++k) Jq[k] = -Jq[k];
  } else if (dq < 0.0) {  // already e₀-aligned: keep R's diagonal positive
    for (int k = 0; k < nv_; ++k) Jq[k] = -Jq[k];
  }
  d_(q) = norm;
  R_.col(q).head(q + 1) = d_.head(q + 1);
  active_[static_cast<std::size_t>(q)] = c;
  side_[static_cast<std::size_t>(q)] = static_cast<signed char>(side);
  in_set_[static_cast<std::size_t>(c)] = static_cast<signed char>(side);
  u_(q) = multiplier;
  nact_ = q + 1;
}

void ActiveSetSolver::drop_constraint(int pos) {
  // Remove column pos of R, then zero the subdiagonal left behind with rotations of rows
  // (j, j+1), applied afterwards to J's columns j, j+1 in one sweep.
  const int q = nact_;
  in_set_[static_cast<std::size_t>(active_[static_cast<std::size_t>(pos)])] = 0;
  for (int j = pos; j + 1 < q; ++j) {
    R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
    active_[static_cast<std::size_t>(j)] = active_[static_cast<std::size_t>(j + 1)];
    side_[static_cast<std::size_t>(j)] = side_[static_cast<std::size_t>(j + 1)];
    u_(j) = u_(j + 1);
  }
  double* cs = rot_c_.data();
  double* sn = rot_s_.data();
  for (int j = pos; j + 1 < q; ++j) {
    double rho;
    givens(R_(j, j), R_(j + 1, j), cs[j], sn[j], rho);
    R_(j, j) = rho;
    R_(j + 1, j) = 0.0;
    for (int k = j + 1; k + 1 < q; ++k) {
      const double a = R_(j, k), b = R_(j + 1, k);
      R_(j, k) = cs[j] * a + sn[j] * b;
      R_(j + 1, k) = -sn[j] * a + cs[j] * b;
    }
  }
  if (pos + 1 < q) rotate_columns_up(J_.data(), nv_, pos, q - 1, cs, sn);
  R_.col(q - 1).setZero();
  nact_ = q - 1;
}

void ActiveSetSolver::compute_eqp() {
  // (EQP): w = Jᵀ g, v = R⁻ᵀ b_W, U = J [v; −w₂], u = R⁻¹ (v + w₁).
  const int q = nact_;
  w_.noalias() = J_.transpose() * cqp_.g();
  compute_multipliers();
  t_.tail(nv_ - q) = -w_.tail(nv_ - q);
  x_.noalias() = J_ * t_;
  gx_current_ = false;
}

void ActiveSetSolver::compute_multipliers() {
  // t₁ = v = R⁻ᵀ b_W, u = R⁻¹ (v + w₁) with w = Jᵀ g given.
  const int q = nact_;
  for (int j = 0; j < q; ++j)
    t_(j) = rhs(active_[static_cast<std::size_t>(j)], side_[static_cast<std::size_t>(j)]);
  if (q > 0) R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().transpose().solveInPlace(t_.head(q));
  u_.head(q) = t_.head(q) + w_.head(q);
  if (q > 0) R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(u_.head(q));
}

void ActiveSetSolver::compute_gx() {
  // Gx = G x: either the stored rows' nonzero prefixes, or the states of q_0 = 0,
  // q_{k+1} = A q_k + B x_k picked at the general rows.
  gx_current_ = true;
  if (mg_ == 0) return;
  if (!g_by_dynamics_) {
    for (int r = 0; r < mg_; ++r) {
      const int len = g_len_[static_cast<std::size_t>(r)];
      Gx_(r) = Gt_.col(r).head(len).dot(x_.head(len));
    }
    return;
  }
  const SparseLayout& L = cqp_.layout();
  const int nx = L.nx, nu = L.nu;
  double* sim = sim_.data();
  const Eigen::MatrixXd& A = cqp_.A();
  const Eigen::MatrixXd& B = cqp_.B();
  mv(B, x_.data(), sim);  // q_1 = B x_0
  for (int k = 1; k < L.N; ++k) {
    double* next = sim + k * nx;
    mv(A, sim + (k - 1) * nx, next);              // A q_k
    mv(B, x_.data() + k * nu, next, true);        // + B x_k
  }
  for (int r = 0; r < mg_; ++r) Gx_(r) = sim[g_state_[static_cast<std::size_t>(r)]];
}

int ActiveSetSolver::most_violated(int& side, double& violation) {
  if (!gx_current_) compute_gx();
  const double tol = settings_.tolerance;
  int best = -1;
  double best_scaled = 0.0;
  violation = 0.0;
  const signed char* in_set = in_set_.data();
  // Input boxes (‖a‖ = 1).
  {
    const double* v = x_.data();
    const double* lo = cqp_.lbU().data();
    const double* hi = cqp_.ubU().data();
    for (int c = 0; c < nv_; ++c) {
      if (in_set[c] != 0) continue;
      const double below = lo[c] - v[c], above = v[c] - hi[c];
      if (below > tol && finite_lower(lo[c])) {
        if (below > best_scaled) {
          best_scaled = below;
          best = c;
          side = +1;
          violation = below;
        }
      } else if (above > tol && finite_upper(hi[c])) {
        if (above > best_scaled) {
          best_scaled = above;
          best = c;
          side = -1;
          violation = above;
        }
      }
    }
  }
  // General rows, violations scaled by 1/‖G_i‖.
  const double* v = Gx_.data();
  const double* lo = cqp_.lbA().data();
  const double* hi = cqp_.ubA().data();
  const double* inv = g_inv_norm_.data();
  for (int r = 0; r < mg_; ++r) {
    if (in_set[nv_ + r] != 0) continue;
    const double below = lo[r] - v[r], above = v[r] - hi[r];
    double viol;
    int s;
    if (below > tol && finite_lower(lo[r])) {
      viol = below;
      s = +1;
    } else if (above > tol && finite_upper(hi[r])) {
      viol = above;
      s = -1;
    } else {
      continue;
    }
    if (inv[r] == 0.0) {  // 0 ∈ [lo, hi] fails for a row with no dependence on U
      side = s;
      violation = kInf;
      return nv_ + r;
    }
    const double scaled = viol * inv[r];
    if (scaled > best_scaled) {
      best_scaled = scaled;
      best = nv_ + r;
      side = s;
      violation = viol;
    }
  }
  return best;
}

SolveStatus ActiveSetSolver::iterate(int& changes) {
  bool refined = true;  // x_, u_ come from compute_eqp for the current W
  for (;;) {
    int p_side = 0;
    double viol = 0.0;
    const int p = most_violated(p_side, viol);
    if (p < 0) {
      if (!refined) {  // recompute the point from the factorization, then check once more
        compute_eqp();
        refined = true;
        continue;
      }
      return SolveStatus::solved;
    }
    if (viol == kInf) {
      infeasible_p_ = p;
      infeasible_side_ = p_side;
      infeasible_alone_ = true;
      return SolveStatus::primal_infeasible;
    }
    refined = false;
    if (changes >= settings_.max_iter) return SolveStatus::max_iterations;
    if (time_limit_reached(settings_.time_limit)) return SolveStatus::time_limit;

    // s_p = n_pᵀ U − b_p < 0; u_plus is the multiplier p accumulates before it is added.
    double s_p = p_side > 0 ? value(p) - lower(p) : upper(p) - value(p);
    double u_plus = 0.0;
    for (;;) {
      compute_d(p, p_side);
      const int q = nact_;
      const double zn = d_.tail(nv_ - q).squaredNorm();
      const bool dependent = zn <= kDependency * d_.squaredNorm();
      if (!dependent) z_.noalias() = J_.rightCols(nv_ - q) * d_.tail(nv_ - q);
      r_.head(q) = d_.head(q);
      if (q > 0) R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r_.head(q));
      // Partial step t1 (drop), full step t2 (add).
      double t1 = kInf;
      int drop = -1;
      for (int j = 0; j < q; ++j) {
        const int c = active_[static_cast<std::size_t>(j)];
        if (r_(j) <= 0.0 || is_equality(c)) continue;
        const double ratio = u_(j) / r_(j);
        if (ratio < t1 || (ratio == t1 && c < active_[static_cast<std::size_t>(drop)])) {
          t1 = ratio;
          drop = j;
        }
      }
      const double t2 = dependent ? kInf : -s_p / zn;
      if (t1 == kInf && t2 == kInf) {
        infeasible_p_ = p;
        infeasible_side_ = p_side;
        return SolveStatus::primal_infeasible;
      }
      const double t = std::min(t1, t2);
      u_.head(q) -= t * r_.head(q);
      u_plus += t;
      if (t2 < kInf) {
        x_ += t * z_;
        gx_current_ = false;
        s_p += t * zn;
      }
      ++changes;
      if (t2 <= t1) {
        add_constraint(p, p_side, u_plus, true);
        ++info_as_.adds;
        record_change(changes, viol, t, "add");
        break;
      }
      u_(drop) = 0.0;
      drop_constraint(drop);
      ++info_as_.drops;
      record_change(changes, viol, t, "drop");
      if (changes >= settings_.max_iter) return SolveStatus::max_iterations;
    }
  }
}

const QpResult& ActiveSetSolver::solve() {
  info_as_.adds = info_as_.drops = 0;
  info_as_.hot_started = false;
  infeasible_p_ = -1;
  infeasible_alone_ = false;
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);
  int changes = 0;
  const bool warm = warm_set_pending_;
  warm_set_pending_ = false;
  if ((!settings_.hot_start && !warm) || !have_set_) {
    reset_working_set();
  } else {
    info_as_.hot_started = nact_ > 0;
    // Drop constraints whose active side became infinite, then those with negative multipliers.
    for (int j = nact_ - 1; j >= 0; --j) {
      const int c = active_[static_cast<std::size_t>(j)];
      if (side_[static_cast<std::size_t>(j)] > 0 ? !finite_lower(lower(c)) : !finite_upper(upper(c))) {
        drop_constraint(j);
        ++changes;
        ++info_as_.drops;
        record_change(changes, IterationRecord::kNone, IterationRecord::kNone, "drop");
      }
    }
  }
  compute_eqp();
  // Drop the most negative multiplier, one at a time (the others change with each drop):
  // w = Jᵀ g follows J's rotations, so each drop costs the update and two q x q solves.
  bool dropped = false;
  while (changes < settings_.max_iter) {
    int worst = -1;
    double most = -settings_.tolerance;
    for (int j = 0; j < nact_; ++j) {
      const int c = active_[static_cast<std::size_t>(j)];
      if (u_(j) >= -settings_.tolerance || is_equality(c)) continue;
      // Multipliers of general rows compared per unit normal (u ‖G_i‖), as the violations are.
      const double inv = c < nv_ ? 1.0 : g_inv_norm_(c - nv_);
      const double sc = inv > 0.0 ? u_(j) / inv : u_(j);
      if (worst < 0 || sc < most) {
        most = sc;
        worst = j;
      }
    }
    if (worst < 0) break;
    const int q = nact_;
    drop_constraint(worst);
    for (int j = worst; j + 1 < q; ++j) {  // the rotations drop_constraint applied to J's columns
      const double a = w_(j), b = w_(j + 1);
      w_(j) = rot_c_(j) * a + rot_s_(j) * b;
      w_(j + 1) = rot_c_(j) * b - rot_s_(j) * a;
    }
    ++changes;
    ++info_as_.drops;
    record_change(changes, IterationRecord::kNone, IterationRecord::kNone, "drop");
    dropped = true;
    compute_multipliers();
  }
  if (dropped) compute_eqp();
  const SolveStatus status = iterate(changes);
  finish(status, changes);
  return result_;
}

void ActiveSetSolver::record_change(int changes, double violation, double step, const char* event) {
  if (!recording()) return;
  IterationRecord r;
  r.iteration = changes;
  r.primal_residual = violation;
  r.step = step;
  r.active = nact_;
  r.event = event;
  record(r);
}

void ActiveSetSolver::finish(SolveStatus status, int changes) {
  info_as_.working_set_size = nact_;
  cqp_.expand(x_, result_.x);
  // Primal residual: violation of the boxes and general rows (the equality rows hold by
  // construction of the expanded states).
  if (!gx_current_) compute_gx();
  double prim = 0.0;
  for (int c = 0; c < nv_ + mg_; ++c) {
    const double v = value(c);
    prim = std::max(prim, std::max(lower(c) - v, v - upper(c)));
  }
  result_.primal_residual = prim;
  recover_dual(false);
  if (certificate_set_) result_.primal_infeasibility_certificate.setZero();
  certificate_set_ = false;
  if (status == SolveStatus::primal_infeasible && infeasible_p_ >= 0) {
    recover_dual(true);
    const double norm = result_.primal_infeasibility_certificate.lpNorm<Eigen::Infinity>();
    if (norm > 0.0) result_.primal_infeasibility_certificate /= norm;
    certificate_set_ = true;
  }
  have_set_ = true;
  end_solve(status, changes);
}

void ActiveSetSolver::recover_dual(bool homogeneous) {
  // Bound rows: y = −σ u for W (OSQP signs), zero elsewhere. Then
  //   y_N = −(QN q_N + q_N + z_N),  y_k = Aᵀ y_{k+1} − (Q q_k + q_k + z_k),  z_0 = 0,
  // and the input rows R u_k + q_u,k − Bᵀ y_{k+1} + w_k are the remaining dual residual.
  // homogeneous = true writes the infeasibility certificate instead: P = 0, q = 0 and the bound
  // rows Σ μ_i n_i = 0 with μ_p = 1, μ_W = −r (δy_i = −σ_i μ_i).
  const SparseLayout& L = cqp_.layout();
  const int nx = L.nx, nu = L.nu, N = L.N;
  const MpcProblem& pb = cqp_.problem();
  Eigen::VectorXd& yv = homogeneous ? result_.primal_infeasibility_certificate : result_.y;
  double* y = yv.data();
  const double* x = result_.x.data();
  const double* qs = qs_.data();
  yv.segment(L.state_bound_row(1), N * nx + nv_).setZero();
  auto row_of = [&](int c) {
    return c < nv_ ? L.input_bound_row(0) + c : cqp_.general_rows()[static_cast<std::size_t>(c - nv_)];
  };
  if (!homogeneous) {
    for (int j = 0; j < nact_; ++j)
      y[row_of(active_[static_cast<std::size_t>(j)])] = -side_[static_cast<std::size_t>(j)] * u_(j);
  } else {
    y[row_of(infeasible_p_)] = -infeasible_side_;
    for (int j = 0; j < nact_ && !infeasible_alone_; ++j)
      y[row_of(active_[static_cast<std::size_t>(j)])] = side_[static_cast<std::size_t>(j)] * r_(j);
  }
  double* lam = lam_.data();
  double* wq = wq_.data();
  double* tmp = tmp_.data();
  double* res = res_.data();
  double obj = 0.0, dual = 0.0;
  for (int k = N; k >= 0; --k) {
    const double* xk = x + L.state(k);
    const double* qk = qs + L.state(k);
    if (homogeneous) {
      for (int i = 0; i < nx; ++i) lam[i] = 0.0;
    } else {
      mv(k < N ? pb.Q : pb.QN, xk, wq);  // symmetric
      for (int i = 0; i < nx; ++i) {
        obj += xk[i] * (0.5 * wq[i] + qk[i]);
        lam[i] = -wq[i] - qk[i];
      }
    }
    if (k >= 1) {
      const double* zk = y + L.state_bound_row(k);
      for (int i = 0; i < nx; ++i) lam[i] -= zk[i];
    }
    if (k < N) {
      const double* y_next = y + (k + 1) * nx;
      mv(At_, y_next, tmp);  // Aᵀ y_{k+1}
      for (int i = 0; i < nx; ++i) lam[i] += tmp[i];
      if (!homogeneous) {
        const double* uk = x + L.input(k);
        const double* quk = qs + L.input(k);
        const double* wk = y + L.input_bound_row(k);
        mv(pb.R, uk, res);  // symmetric
        for (int i = 0; i < nu; ++i) {
          obj += uk[i] * (0.5 * res[i] + quk[i]);
          res[i] += quk[i] + wk[i];
        }
        mv(Bt_, y_next, tmp);  // Bᵀ y_{k+1}
        for (int i = 0; i < nu; ++i) dual = std::max(dual, std::abs(res[i] - tmp[i]));
      }
    }
    for (int i = 0; i < nx; ++i) y[k * nx + i] = lam[i];
  }
  if (!homogeneous) {
    result_.objective = obj;
    result_.dual_residual = dual;
  }
}

}  // namespace

std::vector<std::string> ActiveSetSettings::validate() const {
  detail::SettingsCheck c("active_set");
  c.at_least("max_iter", max_iter, 1);
  c.positive("tolerance", tolerance);
  c.require(time_limit >= 0.0, "time_limit", "must be >= 0 (0 = none)", time_limit);
  return std::move(c).messages();
}

std::unique_ptr<QpSolver> make_active_set_solver(const MpcProblem& problem, const ActiveSetSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  return std::make_unique<ActiveSetSolver>(problem, settings);
}

}  // namespace mpc
