#include "mpc/qp/condensed.hpp"

#include <algorithm>
#include <cmath>

#include "mpc/common/error.hpp"
#include "mpc/linalg/dense_mv.hpp"

namespace mpc {
namespace {

/// Finite value or ±1e30 (|v| ≥ kInfinity means no bound).
double clamp_inf(double v) { return v >= kInfinity ? 1e30 : (v <= -kInfinity ? -1e30 : v); }
bool finite_lower(double v) { return v > -kInfinity; }
bool finite_upper(double v) { return v < kInfinity; }

using detail::mv;

}  // namespace

CondensedQp::CondensedQp(const MpcProblem& problem) : problem_(problem) {
  problem_.validate();
  const int nx = problem_.nx(), nu = problem_.nu(), N = problem_.horizon;
  layout_ = SparseLayout{nx, nu, N};
  n_ = N * nu;
  const Eigen::MatrixXd& A = problem_.model.A;
  const Eigen::MatrixXd& B = problem_.model.B;

  // Γ ((N+1) nx x N nu) and Φ ((N+1) nx x nx): block row k of Γ holds A^{k-1-j} B for j < k.
  Eigen::MatrixXd Gamma = Eigen::MatrixXd::Zero((N + 1) * nx, n_);
  Eigen::MatrixXd Phi((N + 1) * nx, nx);
  Phi.topRows(nx).setIdentity();
  for (int k = 0; k < N; ++k) {
    Phi.middleRows((k + 1) * nx, nx) = A * Phi.middleRows(k * nx, nx);
    if (k > 0) Gamma.block((k + 1) * nx, 0, nx, k * nu) = A * Gamma.block(k * nx, 0, nx, k * nu);
    Gamma.block((k + 1) * nx, k * nu, nx, nu) = B;
  }
  // Q̄ Γ and Q̄ Φ blockwise (Q̄ = blkdiag(Q, ..., Q, QN)).
  Eigen::MatrixXd QG(Gamma.rows(), n_), QP(Phi.rows(), nx);
  for (int k = 0; k <= N; ++k) {
    const Eigen::MatrixXd& W = k < N ? problem_.Q : problem_.QN;
    QG.middleRows(k * nx, nx) = W * Gamma.middleRows(k * nx, nx);
    QP.middleRows(k * nx, nx) = W * Phi.middleRows(k * nx, nx);
  }
  H_ = Gamma.transpose() * QG;
  for (int k = 0; k < N; ++k) H_.block(k * nu, k * nu, nu, nu) += problem_.R;
  H_ = 0.5 * (H_ + H_.transpose()).eval();
  Fx_ = Gamma.transpose() * QP;

  // General rows: state-bound rows (k ≥ 1) with a finite side.
  row_to_general_.assign(static_cast<std::size_t>(N * nx), -1);
  for (int k = 1; k <= N; ++k)
    for (int i = 0; i < nx; ++i)
      if (finite_lower(problem_.x_min(i)) || finite_upper(problem_.x_max(i))) {
        row_to_general_[static_cast<std::size_t>((k - 1) * nx + i)] = static_cast<int>(general_rows_.size());
        general_rows_.push_back(layout_.state_bound_row(k) + i);
      }
  mg_ = static_cast<int>(general_rows_.size());
  G_.resize(mg_, n_);
  PhiG_.resize(mg_, nx);
  xlo_.resize(mg_);
  xhi_.resize(mg_);
  for (int r = 0; r < mg_; ++r) {
    const int srow = general_rows_[static_cast<std::size_t>(r)] - layout_.state_bound_row(1);  // (k-1) nx + i
    const int qrow = nx + srow;                                                                // k nx + i
    G_.row(r) = Gamma.row(qrow);
    PhiG_.row(r) = Phi.row(qrow);
    xlo_(r) = clamp_inf(problem_.x_min(srow % nx));
    xhi_(r) = clamp_inf(problem_.x_max(srow % nx));
  }
  lbU_.resize(n_);
  ubU_.resize(n_);
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < nu; ++i) {
      lbU_(k * nu + i) = clamp_inf(problem_.u_min(i));
      ubU_(k * nu + i) = clamp_inf(problem_.u_max(i));
    }

  At_ = A.transpose();
  Bt_ = B.transpose();
  for (int k = 1; k <= N; ++k)
    for (int i = 0; i < nx; ++i)
      if (row_to_general_[static_cast<std::size_t>((k - 1) * nx + i)] < 0)
        free_rows_.push_back(layout_.state_bound_row(k) + i);
  e_.resize(nx, N);
  for (int k = 0; k < N; ++k) e_.col(k) = problem_.model.c;
  lam_.resize(nx);
  tmp_.resize(nx);
  d_.resize((N + 1) * nx);
  QbarD_.resize(nx, N + 1);
  gc_.resize(n_);
  dG_.resize(mg_);
  gq_ = Eigen::VectorXd::Zero(n_);
  gx_.resize(n_);
  x0_ = Eigen::VectorXd::Zero(nx);
  g_.resize(n_);
  lbA_.resize(mg_);
  ubA_.resize(mg_);
  recompute_affine();
  assemble_g();
  assemble_bounds();
}

int CondensedQp::general_row_of(int sparse_row) const {
  const int first = layout_.state_bound_row(1);
  const int i = sparse_row - first;
  if (i < 0 || i >= layout_.N * layout_.nx) return -1;
  return row_to_general_[static_cast<std::size_t>(i)];
}

void CondensedQp::recompute_affine() {
  // d_0 = 0, d_{k+1} = A d_k + e_k; g_c = Γᵀ (Q̄ d) by the backward recursion.
  const int nx = layout_.nx, nu = layout_.nu, N = layout_.N;
  const Eigen::MatrixXd& A = problem_.model.A;
  const Eigen::MatrixXd& B = problem_.model.B;
  d_.head(nx).setZero();
  for (int k = 0; k < N; ++k) {
    d_.segment((k + 1) * nx, nx).noalias() = A * d_.segment(k * nx, nx);
    d_.segment((k + 1) * nx, nx) += e_.col(k);
  }
  for (int k = 0; k <= N; ++k) QbarD_.col(k).noalias() = (k < N ? problem_.Q : problem_.QN) * d_.segment(k * nx, nx);
  lam_ = QbarD_.col(N);
  for (int k = N - 1; k >= 0; --k) {
    gc_.segment(k * nu, nu).noalias() = B.transpose() * lam_;
    if (k == 0) break;
    tmp_.noalias() = A.transpose() * lam_;
    lam_ = QbarD_.col(k) + tmp_;
  }
  for (int r = 0; r < mg_; ++r)
    dG_(r) = d_(nx + general_rows_[static_cast<std::size_t>(r)] - layout_.state_bound_row(1));
}

void CondensedQp::assemble_g() {
  gx_.noalias() = Fx_ * x0_;
  gx_ += gc_;
  g_ = gq_ + gx_;
}

void CondensedQp::assemble_bounds() {
  // lbA = x_lo,sel − Φ_sel x̂ − d_sel (ubA likewise); infinite sides stay infinite.
  lbA_.noalias() = PhiG_ * x0_;
  lbA_ += dG_;
  for (int r = 0; r < mg_; ++r) {
    const double free = lbA_(r);
    ubA_(r) = finite_upper(xhi_(r)) ? xhi_(r) - free : 1e30;
    lbA_(r) = finite_lower(xlo_(r)) ? xlo_(r) - free : -1e30;
  }
}

void CondensedQp::update(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                         const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  const int nx = layout_.nx, nu = layout_.nu, N = layout_.N;
  (void)nx;
  eigen_assert(x0.size() == nx && x_ref.rows() == nx && x_ref.cols() == N + 1);
  eigen_assert(u_ref.rows() == nu && u_ref.cols() == N);
  const Eigen::MatrixXd& A = problem_.model.A;
  const Eigen::MatrixXd& B = problem_.model.B;
  // q_x,k = −Q r_k (−QN r_N), q_u,k = −R u_ref,k; g_q = Γᵀ q_x + q_u.
  lam_.noalias() = -problem_.QN * x_ref.col(N);
  for (int k = N - 1; k >= 0; --k) {
    gq_.segment(k * nu, nu).noalias() = B.transpose() * lam_;
    gq_.segment(k * nu, nu).noalias() -= problem_.R * u_ref.col(k);
    if (k == 0) break;
    tmp_.noalias() = A.transpose() * lam_;
    lam_ = tmp_;
    lam_.noalias() -= problem_.Q * x_ref.col(k);
  }
  x0_ = x0;
  assemble_g();
  assemble_bounds();
}

bool CondensedQp::update_from_sparse(const Eigen::Ref<const Eigen::VectorXd>& q,
                                     const Eigen::Ref<const Eigen::VectorXd>& l,
                                     const Eigen::Ref<const Eigen::VectorXd>& u) {
  const bool ok_q = update_linear(q);
  const bool ok_b = update_bounds_from_sparse(l, u);
  return ok_q && ok_b;
}

bool CondensedQp::update_linear(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int nx = layout_.nx, nu = layout_.nu, N = layout_.N;
  if (q.size() != layout_.n() || !q.allFinite()) return false;
  // λ_N = q_N; (g_q)_k = Bᵀ λ_{k+1} + q_u,k; λ_k = q_k + Aᵀ λ_{k+1}.
  double* lam = lam_.data();
  double* tmp = tmp_.data();
  const double* qd = q.data();
  for (int i = 0; i < nx; ++i) lam[i] = qd[layout_.state(N) + i];
  for (int k = N - 1; k >= 0; --k) {
    double* gk = gq_.data() + k * nu;
    mv(Bt_, lam, gk);  // Bᵀ λ
    for (int i = 0; i < nu; ++i) gk[i] += qd[layout_.input(k) + i];
    if (k == 0) break;
    mv(At_, lam, tmp);  // Aᵀ λ
    for (int i = 0; i < nx; ++i) lam[i] = qd[layout_.state(k) + i] + tmp[i];
  }
  g_ = gq_ + gx_;
  return true;
}

bool CondensedQp::update_bounds_from_sparse(const Eigen::Ref<const Eigen::VectorXd>& l,
                                            const Eigen::Ref<const Eigen::VectorXd>& u) {
  const int nx = layout_.nx, N = layout_.N;
  if (l.size() != layout_.m() || u.size() != layout_.m()) return false;
  const double* lo = l.data();
  const double* hi = u.data();
  // Initial state and dynamics rows are equalities (row nx + i is entry i of e_, column-major).
  for (int i = 0; i < (N + 1) * nx; ++i)
    if (!(lo[i] == hi[i]) || !std::isfinite(lo[i])) return false;
  for (int i = 0; i < nx; ++i) x0_(i) = lo[i];
  double* e = e_.data();
  bool offsets_changed = false;
  for (int i = 0; i < N * nx; ++i)
    if (e[i] != lo[nx + i]) {
      e[i] = lo[nx + i];
      offsets_changed = true;
    }
  // State bounds: general rows take them, rows without one must stay infinite.
  for (int r = 0; r < mg_; ++r) {
    const int row = general_rows_[static_cast<std::size_t>(r)];
    if (!(lo[row] <= hi[row])) return false;
    xlo_(r) = lo[row];
    xhi_(r) = hi[row];
  }
  for (const int row : free_rows_)
    if (!(lo[row] <= hi[row]) || finite_lower(lo[row]) || finite_upper(hi[row])) return false;
  const int first = layout_.input_bound_row(0);
  for (int j = 0; j < n_; ++j) {
    if (!(lo[first + j] <= hi[first + j])) return false;
    lbU_(j) = lo[first + j];
    ubU_(j) = hi[first + j];
  }
  if (offsets_changed) recompute_affine();
  assemble_g();
  assemble_bounds();
  return true;
}

void CondensedQp::expand(const Eigen::Ref<const Eigen::VectorXd>& U, Eigen::Ref<Eigen::VectorXd> x_sparse) const {
  const int nx = layout_.nx, nu = layout_.nu, N = layout_.N;
  eigen_assert(U.size() == n_ && x_sparse.size() == layout_.n());
  // q_0 = x̂, q_{k+1} = A q_k + B u_k + e_k.
  double* x = x_sparse.data();
  for (int i = 0; i < nx; ++i) x[i] = x0_(i);
  for (int k = 0; k < N; ++k) {
    double* next = x + layout_.state(k + 1);
    const double* e = e_.data() + k * nx;
    for (int i = 0; i < nx; ++i) next[i] = e[i];
    mv(problem_.model.A, x + layout_.state(k), next, true);  // + A q_k
    mv(problem_.model.B, U.data() + k * nu, next, true);     // + B u_k
  }
  x_sparse.segment(layout_.input(0), n_) = U;
}

// --- Constraint forms ----------------------------------------------------------------------

BoundsPlusGeneral to_bounds_plus_general(const SparseMatrix& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  if (l.size() != m || u.size() != m) throw InputError("to_bounds_plus_general", "l and u must have A.rows() entries");
  const Eigen::SparseMatrix<double, Eigen::RowMajor, int> Ar(A);
  BoundsPlusGeneral out;
  out.lb = Eigen::VectorXd::Constant(n, -kInfinity);
  out.ub = Eigen::VectorXd::Constant(n, kInfinity);
  std::vector<Eigen::Triplet<double>> tg;
  std::vector<double> lbA, ubA;
  for (int i = 0; i < m; ++i) {
    const bool has_lo = finite_lower(l(i)), has_hi = finite_upper(u(i));
    if (!has_lo && !has_hi) continue;
    int nnz = 0, col = -1;
    double a = 0.0;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor, int>::InnerIterator it(Ar, i); it; ++it)
      if (it.value() != 0.0) {
        ++nnz;
        col = static_cast<int>(it.col());
        a = it.value();
      }
    if (nnz == 1) {
      // a x_j ∈ [l, u]  ⇔  x_j ∈ [l/a, u/a] (a > 0) or [u/a, l/a] (a < 0).
      double lo = a > 0 ? l(i) / a : u(i) / a;
      double hi = a > 0 ? u(i) / a : l(i) / a;
      if (!(a > 0 ? has_lo : has_hi)) lo = -kInfinity;
      if (!(a > 0 ? has_hi : has_lo)) hi = kInfinity;
      out.lb(col) = std::max(out.lb(col), lo);
      out.ub(col) = std::min(out.ub(col), hi);
      continue;
    }
    const int r = static_cast<int>(out.general_rows.size());
    for (Eigen::SparseMatrix<double, Eigen::RowMajor, int>::InnerIterator it(Ar, i); it; ++it)
      tg.emplace_back(r, static_cast<int>(it.col()), it.value());
    out.general_rows.push_back(i);
    lbA.push_back(has_lo ? l(i) : -kInfinity);
    ubA.push_back(has_hi ? u(i) : kInfinity);
  }
  const int mg = static_cast<int>(out.general_rows.size());
  out.A.resize(mg, n);
  out.A.setFromTriplets(tg.begin(), tg.end());
  out.A.makeCompressed();
  out.lbA = Eigen::Map<const Eigen::VectorXd>(lbA.data(), mg);
  out.ubA = Eigen::Map<const Eigen::VectorXd>(ubA.data(), mg);
  return out;
}

OneSided to_one_sided(const SparseMatrix& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  if (l.size() != m || u.size() != m) throw InputError("to_one_sided", "l and u must have A.rows() entries");
  const Eigen::SparseMatrix<double, Eigen::RowMajor, int> Ar(A);
  OneSided out;
  std::vector<Eigen::Triplet<double>> tc;
  std::vector<double> d;
  auto add = [&](int i, int sign, double rhs) {
    const int r = static_cast<int>(out.source_row.size());
    for (Eigen::SparseMatrix<double, Eigen::RowMajor, int>::InnerIterator it(Ar, i); it; ++it)
      tc.emplace_back(r, static_cast<int>(it.col()), sign * it.value());
    out.source_row.push_back(i);
    out.sign.push_back(sign);
    d.push_back(rhs);
  };
  for (int i = 0; i < m; ++i)
    if (finite_lower(l(i))) add(i, -1, -l(i));  // −a x ≤ −l
  for (int i = 0; i < m; ++i)
    if (finite_upper(u(i))) add(i, +1, u(i));  //  a x ≤ u
  const int m1 = static_cast<int>(out.source_row.size());
  out.C.resize(m1, n);
  out.C.setFromTriplets(tc.begin(), tc.end());
  out.C.makeCompressed();
  out.d = Eigen::Map<const Eigen::VectorXd>(d.data(), m1);
  return out;
}

}  // namespace mpc
