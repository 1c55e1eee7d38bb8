#include "stage_kkt.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace mpc::detail {
namespace {
using MapMat = Eigen::Map<Eigen::MatrixXd>;
}  // namespace

int StageKkt::index(int stage, int row, int col) const { return diag_at_[stage] + col * size_[stage] + row; }

int StageKkt::sub_index(int stage, int row, int col) const { return sub_at_[stage] + col * coupled_[stage] + row; }

int StageKkt::entry(int i, int j) const {
  int si = stage_of_[i], sj = stage_of_[j];
  int oi = offset_of_[i], oj = offset_of_[j];
  if (si == sj) return index(si, std::max(oi, oj), std::min(oi, oj));
  if (si < sj) {
    std::swap(si, sj);
    std::swap(oi, oj);
  }
  if (si != sj + 1 || oi >= coupled_[sj]) return -1;
  return sub_index(sj, oi, oj);
}

bool StageKkt::analyze(const SparseLayout& layout, const SparseMatrix& P_upper, const SparseMatrix& A) {
  analyzed_ = false;
  const int nx = layout.nx, nu = layout.nu, N = layout.N;
  n_ = layout.n();
  N_ = N;
  if (N < 1 || nx < 1 || P_upper.rows() != n_ || P_upper.cols() != n_ || A.cols() != n_) return false;
  stage_of_.assign(static_cast<std::size_t>(n_), 0);
  offset_of_.assign(static_cast<std::size_t>(n_), 0);
  size_.assign(static_cast<std::size_t>(N) + 1, nx + nu);
  size_[N] = nx;
  start_.assign(static_cast<std::size_t>(N) + 1, 0);
  for (int k = 1; k <= N; ++k) start_[k] = start_[k - 1] + size_[k - 1];
  perm_.assign(static_cast<std::size_t>(n_), 0);
  for (int k = 0; k <= N; ++k) {
    for (int i = 0; i < nx; ++i) {
      const int j = layout.state(k) + i;
      stage_of_[j] = k;
      offset_of_[j] = i;
      perm_[start_[k] + i] = j;
    }
    if (k == N) continue;
    for (int i = 0; i < nu; ++i) {
      const int j = layout.input(k) + i;
      stage_of_[j] = k;
      offset_of_[j] = nx + i;
      perm_[start_[k] + nx + i] = j;
    }
  }

  // Row access to A.
  const int m = static_cast<int>(A.rows());
  const int* ao = A.outerIndexPtr();
  const int* ai = A.innerIndexPtr();
  a_row_.assign(static_cast<std::size_t>(m) + 1, 0);
  for (int p = 0; p < ao[n_]; ++p) ++a_row_[ai[p] + 1];
  for (int i = 0; i < m; ++i) a_row_[i + 1] += a_row_[i];
  a_col_.assign(static_cast<std::size_t>(ao[n_]), 0);
  a_pos_.assign(static_cast<std::size_t>(ao[n_]), 0);
  {
    std::vector<int> next(a_row_.begin(), a_row_.end() - 1);
    for (int j = 0; j < n_; ++j) {
      for (int p = ao[j]; p < ao[j + 1]; ++p) {
        const int slot = next[ai[p]]++;
        a_col_[slot] = j;
        a_pos_[slot] = p;
      }
    }
  }

  // Couplings: every P entry and every pair in a row within neighbouring stages; c_k from the
  // rows of block k+1 they reach.
  coupled_.assign(static_cast<std::size_t>(N), 0);
  auto couple = [&](int i, int j) {
    int si = stage_of_[i], sj = stage_of_[j], oi = offset_of_[i];
    if (si < sj) {
      std::swap(si, sj);
      oi = offset_of_[j];
    }
    if (si - sj > 1) return false;
    if (si == sj + 1) coupled_[sj] = std::max(coupled_[sj], oi + 1);
    return true;
  };
  const int* po = P_upper.outerIndexPtr();
  const int* pi = P_upper.innerIndexPtr();
  for (int j = 0; j < n_; ++j) {
    for (int p = po[j]; p < po[j + 1]; ++p) {
      if (!couple(pi[p], j)) return false;
    }
  }
  for (int i = 0; i < m; ++i) {
    // Stage range of the row first (a row spanning more than two stages is rejected without
    // its pairs), then the rows of the later stage it reaches.
    int lo = N + 1, hi = -1;
    for (int p = a_row_[i]; p < a_row_[i + 1]; ++p) {
      lo = std::min(lo, stage_of_[a_col_[p]]);
      hi = std::max(hi, stage_of_[a_col_[p]]);
    }
    if (hi < 0) continue;
    if (hi - lo > 1) return false;
    if (hi == lo) continue;
    for (int p = a_row_[i]; p < a_row_[i + 1]; ++p) {
      if (stage_of_[a_col_[p]] == hi) coupled_[lo] = std::max(coupled_[lo], offset_of_[a_col_[p]] + 1);
    }
  }

  diag_at_.assign(static_cast<std::size_t>(N) + 1, 0);
  sub_at_.assign(static_cast<std::size_t>(N), 0);
  int at = 0;
  for (int k = 0; k <= N; ++k) {
    diag_at_[k] = at;
    at += size_[k] * size_[k];
    if (k < N) {
      sub_at_[k] = at;
      at += coupled_[k] * size_[k];
    }
  }
  values_ = at;
  for (auto& g : gram_) g.assign(static_cast<std::size_t>(values_), 0.0);
  factor_.assign(static_cast<std::size_t>(values_), 0.0);
  transposed_.assign(static_cast<std::size_t>(values_), 0.0);
  diag_inv_.assign(static_cast<std::size_t>(n_), 0.0);
  work_.assign(static_cast<std::size_t>(n_), 0.0);
  analyzed_ = true;
  return true;
}

void StageKkt::set_rows(const SparseMatrix& A, const int* row_class) {
  for (auto& g : gram_) std::fill(g.begin(), g.end(), 0.0);
  const double* av = A.valuePtr();
  const int m = static_cast<int>(a_row_.size()) - 1;
  for (int i = 0; i < m; ++i) {
    double* g = gram_[static_cast<std::size_t>(row_class[i])].data();
    for (int p1 = a_row_[i]; p1 < a_row_[i + 1]; ++p1) {
      const double v1 = av[a_pos_[p1]];
      const int j1 = a_col_[p1];
      for (int p2 = p1; p2 < a_row_[i + 1]; ++p2) g[entry(j1, a_col_[p2])] += v1 * av[a_pos_[p2]];
    }
  }
}

bool StageKkt::factor(const SparseMatrix& P_upper, double sigma, const std::array<double, kClasses>& weight,
                      const double* diag) {
  std::fill(factor_.begin(), factor_.end(), 0.0);
  double* h = factor_.data();
  for (int c = 0; c < kClasses; ++c) {
    if (weight[c] == 0.0) continue;
    const double w = weight[c];
    const double* g = gram_[c].data();
    for (int p = 0; p < values_; ++p) h[p] += w * g[p];
  }
  const int* po = P_upper.outerIndexPtr();
  const int* pi = P_upper.innerIndexPtr();
  const double* pv = P_upper.valuePtr();
  for (int j = 0; j < n_; ++j) {
    h[entry(j, j)] += diag ? sigma + diag[j] : sigma;
    for (int p = po[j]; p < po[j + 1]; ++p) h[entry(pi[p], j)] += pv[p];
  }
  for (int k = 0; k <= N_; ++k) {
    const int b = size_[k];
    MapMat L(h + diag_at_[k], b, b);
    if (k > 0) {
      const int c = coupled_[k - 1];
      MapMat W(h + sub_at_[k - 1], c, size_[k - 1]);
      if (c > 0) L.topLeftCorner(c, c).selfadjointView<Eigen::Lower>().rankUpdate(W, -1.0);
    }
    if (Eigen::internal::llt_inplace<double, Eigen::Lower>::blocked(L) >= 0) return false;
    for (int j = 0; j < b; ++j) {
      if (!(L(j, j) > 0.0) || !std::isfinite(L(j, j))) return false;
    }
    if (k < N_ && coupled_[k] > 0) {
      MapMat W(h + sub_at_[k], coupled_[k], b);
      L.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(W);
    }
  }
  for (int k = 0; k <= N_; ++k) {
    const int b = size_[k];
    MapMat(transposed_.data() + diag_at_[k], b, b) = MapMat(h + diag_at_[k], b, b).transpose();
    for (int j = 0; j < b; ++j) diag_inv_[start_[k] + j] = 1.0 / h[index(k, j, j)];
    if (k < N_) {
      const int c = coupled_[k];
      MapMat(transposed_.data() + sub_at_[k], b, c) = MapMat(h + sub_at_[k], c, b).transpose();
    }
  }
  return true;
}

void StageKkt::solve_in_place(double* x) {
  double* __restrict w = work_.data();
  const double* __restrict h = factor_.data();
  const double* __restrict ht = transposed_.data();
  const double* __restrict dinv = diag_inv_.data();
  for (int p = 0; p < n_; ++p) w[p] = x[perm_[p]];
  // L y = t, stage by stage: v_k ← v_k − W_{k−1} y_{k−1} on the coupled rows, then the
  // column-oriented forward substitution with L_k.
  for (int k = 0; k <= N_; ++k) {
    const int b = size_[k];
    double* __restrict v = w + start_[k];
    if (k > 0) {
      const int c = coupled_[k - 1], bp = size_[k - 1];
      const double* __restrict W = h + sub_at_[k - 1];
      const double* __restrict yp = w + start_[k - 1];
      for (int j = 0; j < bp; ++j) {
        const double a = yp[j];
        const double* __restrict col = W + j * c;
        for (int r = 0; r < c; ++r) v[r] -= col[r] * a;
      }
    }
    const double* __restrict L = h + diag_at_[k];
    for (int j = 0; j < b; ++j) {
      const double vj = v[j] * dinv[start_[k] + j];
      v[j] = vj;
      const double* __restrict col = L + j * b;
      for (int r = j + 1; r < b; ++r) v[r] -= col[r] * vj;
    }
  }
  // Lᵀ x = y, backwards: v_k ← v_k − W_kᵀ x_{k+1}, then the backward substitution with the
  // columns of L_kᵀ.
  for (int k = N_; k >= 0; --k) {
    const int b = size_[k];
    double* __restrict v = w + start_[k];
    if (k < N_) {
      const int c = coupled_[k];
      const double* __restrict Wt = ht + sub_at_[k];
      const double* __restrict xn = w + start_[k + 1];
      for (int r = 0; r < c; ++r) {
        const double a = xn[r];
        const double* __restrict col = Wt + r * b;
        for (int j = 0; j < b; ++j) v[j] -= col[j] * a;
      }
    }
    const double* __restrict U = ht + diag_at_[k];
    for (int j = b - 1; j >= 0; --j) {
      const double xj = v[j] * dinv[start_[k] + j];
      v[j] = xj;
      const double* __restrict col = U + j * b;
      for (int r = 0; r < j; ++r) v[r] -= col[r] * xj;
    }
  }
  for (int p = 0; p < n_; ++p) x[perm_[p]] = w[p];
}

}  // namespace mpc::detail
