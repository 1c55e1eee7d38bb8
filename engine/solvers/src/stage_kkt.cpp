#include "stage_kkt.hpp"

#include <algorithm>
#include <cmath>

#include "mpc/linalg/dense_mv.hpp"

namespace mpc::detail {

int StageKkt::index(int stage, int row, int col) const {
  return panel_at_[stage] + col * (size_[stage] + coupled_[stage]) + row;
}

int StageKkt::sub_index(int stage, int row, int col) const { return index(stage, size_[stage] + row, col); }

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
  n_ = layout.n();
  N_ = layout.N;
  if (layout.N < 1 || layout.nx < 1 || P_upper.rows() != n_ || P_upper.cols() != n_ || A.cols() != n_) return false;
  number_variables(layout);
  index_rows(A);
  if (!find_couplings(P_upper)) return false;
  allocate_panels();
  group_rows(A);
  set_value_slots(P_upper, static_cast<int>(A.rows()));
  analyzed_ = true;
  return true;
}

void StageKkt::number_variables(const SparseLayout& layout) {
  const int nx = layout.nx, nu = layout.nu, N = layout.N;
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
}

void StageKkt::index_rows(const SparseMatrix& A) {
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
}

bool StageKkt::find_couplings(const SparseMatrix& P_upper) {
  const int N = N_;
  const int m = static_cast<int>(a_row_.size()) - 1;
  // Every P entry and every pair in a row within neighbouring stages; c_k from the rows of
  // block k+1 they reach.
  coupled_.assign(static_cast<std::size_t>(N) + 1, 0);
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

  return true;
}

void StageKkt::allocate_panels() {
  const int N = N_;
  panel_at_.assign(static_cast<std::size_t>(N) + 1, 0);
  int at = 0;
  for (int k = 0; k <= N; ++k) {
    panel_at_[k] = at;
    at += (size_[k] + coupled_[k]) * size_[k];
  }
  values_ = at;
  inv_at_.assign(static_cast<std::size_t>(N) + 1, 0);
  int inv = 0;
  for (int k = 0; k <= N; ++k) {
    inv_at_[k] = inv;
    inv += static_cast<int>(inv_blocks_size(size_[k]));
  }
  inv_blocks_.assign(static_cast<std::size_t>(inv), 0.0);
}

void StageKkt::group_rows(const SparseMatrix& A) {
  const int N = N_;
  const int m = static_cast<int>(A.rows());
  const int* ao = A.outerIndexPtr();
  std::vector<int> first(static_cast<std::size_t>(m), -1);
  group_ptr_.assign(static_cast<std::size_t>(N) + 2, 0);
  single_row_.clear();
  single_pos_.clear();
  single_apos_.clear();
  empty_rows_.clear();
  for (int i = 0; i < m; ++i) {
    const int entries = a_row_[i + 1] - a_row_[i];
    if (entries == 0) {
      empty_rows_.push_back(i);
      continue;
    }
    if (entries == 1) {
      const int p = a_row_[i];
      single_row_.push_back(i);
      single_pos_.push_back(start_[stage_of_[a_col_[p]]] + offset_of_[a_col_[p]]);
      single_apos_.push_back(a_pos_[p]);
      continue;
    }
    int lo = N;
    for (int p = a_row_[i]; p < a_row_[i + 1]; ++p) lo = std::min(lo, stage_of_[a_col_[p]]);
    first[i] = lo;
    ++group_ptr_[lo + 1];
  }
  for (int k = 0; k <= N; ++k) group_ptr_[k + 1] += group_ptr_[k];
  group_rows_.assign(static_cast<std::size_t>(group_ptr_[N + 1]), 0);
  group_slot_.assign(static_cast<std::size_t>(ao[n_]), -1);
  group_at_.assign(static_cast<std::size_t>(N) + 1, 0);
  int at = 0;
  for (int k = 0; k <= N; ++k) {
    group_at_[k] = at;
    at += (group_ptr_[k + 1] - group_ptr_[k]) * (size_[k] + coupled_[k]);
  }
  group_values_.assign(static_cast<std::size_t>(at), 0.0);
  group_work_.assign(static_cast<std::size_t>(group_ptr_[N + 1]), 0.0);
  single_val_.assign(single_row_.size(), 0.0);
  {
    std::vector<int> next(group_ptr_.begin(), group_ptr_.end() - 1);
    for (int i = 0; i < m; ++i) {
      const int k = first[i];
      if (k < 0) continue;
      const int g = next[k]++;
      group_rows_[g] = i;
      const int r = g - group_ptr_[k], rows = group_ptr_[k + 1] - group_ptr_[k];
      for (int p = a_row_[i]; p < a_row_[i + 1]; ++p) {
        const int col = start_[stage_of_[a_col_[p]]] + offset_of_[a_col_[p]] - start_[k];
        group_slot_[a_pos_[p]] = group_at_[k] + col * rows + r;
      }
    }
  }
}

void StageKkt::set_value_slots(const SparseMatrix& P_upper, int m) {
  const int* po = P_upper.outerIndexPtr();
  const int* pi = P_upper.innerIndexPtr();
  p_slot_.assign(static_cast<std::size_t>(po[n_]), 0);
  diag_slot_.assign(static_cast<std::size_t>(n_), 0);
  for (int j = 0; j < n_; ++j) {
    diag_slot_[j] = entry(j, j);
    for (int p = po[j]; p < po[j + 1]; ++p) p_slot_[p] = entry(pi[p], j);
  }
  for (auto& g : gram_) g.assign(static_cast<std::size_t>(values_), 0.0);
  factor_.assign(static_cast<std::size_t>(values_), 0.0);
  diag_inv_.assign(static_cast<std::size_t>(n_), 0.0);
  work_.assign(static_cast<std::size_t>(n_), 0.0);
  work2_.assign(static_cast<std::size_t>(n_), 0.0);
  row_work_.assign(static_cast<std::size_t>(m), 0.0);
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
  const int nnz = static_cast<int>(group_slot_.size());
  for (int p = 0; p < nnz; ++p) {
    if (group_slot_[p] >= 0) group_values_[group_slot_[p]] = av[p];
  }
  for (std::size_t s = 0; s < single_row_.size(); ++s) single_val_[s] = av[single_apos_[s]];
}

bool StageKkt::factor(const SparseMatrix& P_upper, double sigma, const std::array<double, kClasses>& weight,
                      const double* diag) {
  // Σ_c weight[c] G_c in one pass over the lower part of each panel (the strict upper triangle
  // of a diagonal block is neither read nor written), then P and the diagonal by their slots.
  double* h = factor_.data();
  const double w0 = weight[0], w1 = weight[1], w2 = weight[2];
  const double* g0 = gram_[0].data();
  const double* g1 = gram_[1].data();
  const double* g2 = gram_[2].data();
  static_assert(kClasses == 3);
  // One class weighted (polishing: the equality rows alone) reads one Gram matrix.
  const int weighted = (w0 != 0.0) + (w1 != 0.0) + (w2 != 0.0);
  const double w_one = w0 != 0.0 ? w0 : (w1 != 0.0 ? w1 : w2);
  const double* g_one = w0 != 0.0 ? g0 : (w1 != 0.0 ? g1 : g2);
  for (int k = 0; k <= N_; ++k) {
    const int b = size_[k], ld = b + coupled_[k];
    for (int j = 0; j < b; ++j) {
      const int a = panel_at_[k] + j * ld;
      if (weighted == 1) {
        for (int p = a + j; p < a + ld; ++p) h[p] = w_one * g_one[p];
      } else {
        for (int p = a + j; p < a + ld; ++p) h[p] = w0 * g0[p] + w1 * g1[p] + w2 * g2[p];
      }
    }
  }
  const double* pv = P_upper.valuePtr();
  const int nnz = static_cast<int>(p_slot_.size());
  for (int p = 0; p < nnz; ++p) h[p_slot_[p]] += pv[p];
  for (int j = 0; j < n_; ++j) h[diag_slot_[j]] += diag ? sigma + diag[j] : sigma;
  // Panel k: L_k L_kᵀ = H_kk − W_{k−1} W_{k−1}ᵀ (on the c_{k−1} leading rows) and
  // W_k = H_{k+1,k} L_k⁻ᵀ, in one partial factor of [H_kk; H_{k+1,k}].
  for (int k = 0; k <= N_; ++k) {
    const int b = size_[k], ld = b + coupled_[k];
    double* panel = h + panel_at_[k];
    if (k > 0 && coupled_[k - 1] > 0) {
      const int c = coupled_[k - 1], ldp = size_[k - 1] + c;
      const double* W = h + panel_at_[k - 1] + size_[k - 1];
      gemm_nt<Store::sub, true>(c, c, size_[k - 1], W, ldp, W, 1, ldp, panel, ld);
    }
    if (!potrf_l(ld, b, panel, ld, nullptr, 0, 0, diag_inv_.data() + start_[k], inv_blocks_.data() + inv_at_[k])) {
      return false;
    }
    for (int j = 0; j < b; ++j) {
      if (!std::isfinite(panel[j * ld + j])) return false;
    }
  }
  return true;
}

void StageKkt::solve_stage_order(double* t) const {
  const double* h = factor_.data();
  const double* dinv = diag_inv_.data();
  // L y = t, stage by stage: v_k ← v_k − W_{k−1} y_{k−1} on the coupled rows, then L_k.
  for (int k = 0; k <= N_; ++k) {
    const int b = size_[k], ld = b + coupled_[k];
    double* v = t + start_[k];
    if (k > 0 && coupled_[k - 1] > 0) {
      const int bp = size_[k - 1], ldp = bp + coupled_[k - 1];
      gemv_n<Store::sub>(coupled_[k - 1], bp, h + panel_at_[k - 1] + bp, ldp, t + start_[k - 1], v);
    }
    trsv_ln(b, h + panel_at_[k], ld, v, dinv + start_[k], inv_blocks_.data() + inv_at_[k]);
  }
  // Lᵀ x = y, backwards: v_k ← v_k − W_kᵀ x_{k+1}, then L_kᵀ.
  for (int k = N_; k >= 0; --k) {
    const int b = size_[k], c = coupled_[k], ld = b + c;
    double* v = t + start_[k];
    if (c > 0) gemv_t<Store::sub>(c, b, h + panel_at_[k] + b, ld, t + start_[k + 1], v);
    trsv_lt(b, h + panel_at_[k], ld, v, dinv + start_[k], inv_blocks_.data() + inv_at_[k]);
  }
}

void StageKkt::solve_in_place(double* x) {
  double* w = work_.data();
  for (int p = 0; p < n_; ++p) w[p] = x[perm_[p]];
  solve_stage_order(w);
  for (int p = 0; p < n_; ++p) x[perm_[p]] = w[p];
}

void StageKkt::add_at(const double* v, double* s) {
  double* g = group_work_.data();
  const double* gv = group_values_.data();
  for (std::size_t e = 0; e < single_row_.size(); ++e) s[single_pos_[e]] += single_val_[e] * v[single_row_[e]];
  for (int k = 0; k <= N_; ++k) {
    const int g0 = group_ptr_[k], rows = group_ptr_[k + 1] - g0;
    if (rows == 0) continue;
    for (int j = 0; j < rows; ++j) g[g0 + j] = v[group_rows_[g0 + j]];
    gemv_t<Store::add>(rows, size_[k] + coupled_[k], gv + group_at_[k], rows, g + g0, s + start_[k]);
  }
}

void StageKkt::a_times(const double* t, double* y) {
  double* g = group_work_.data();
  const double* gv = group_values_.data();
  for (std::size_t e = 0; e < single_row_.size(); ++e) y[single_row_[e]] = single_val_[e] * t[single_pos_[e]];
  for (int k = 0; k <= N_; ++k) {
    const int g0 = group_ptr_[k], rows = group_ptr_[k + 1] - g0;
    if (rows == 0) continue;
    gemv_n<Store::assign>(rows, size_[k] + coupled_[k], gv + group_at_[k], rows, t + start_[k], g + g0);
    for (int j = 0; j < rows; ++j) y[group_rows_[g0 + j]] = g[g0 + j];
  }
  for (const int i : empty_rows_) y[i] = 0.0;
}

void StageKkt::reduced_solve(const double* weight, double* r) {
  double* t = work_.data();
  double* row = row_work_.data();
  const int m = static_cast<int>(row_work_.size());
  double* nu = r + n_;
  // t = r_x + Aᵀ diag(weight) r_z, in stage order.
  for (int p = 0; p < n_; ++p) t[p] = r[perm_[p]];
  for (int i = 0; i < m; ++i) row[i] = weight[i] * nu[i];
  add_at(row, t);
  solve_stage_order(t);
  for (int p = 0; p < n_; ++p) r[perm_[p]] = t[p];
  // ν = diag(weight) (A x − r_z); a row of weight 0 has ν_i = −r_i.
  a_times(t, row);
  for (int i = 0; i < m; ++i) nu[i] = weight[i] == 0.0 ? -nu[i] : weight[i] * (row[i] - nu[i]);
}

void StageKkt::multiply(const double* x, const double* v, double* y, double* w) {
  double* t = work_.data();
  double* s = work2_.data();
  for (int p = 0; p < n_; ++p) {
    t[p] = x[perm_[p]];
    s[p] = 0.0;
  }
  a_times(t, y);
  add_at(v, s);
  for (int p = 0; p < n_; ++p) w[perm_[p]] = s[p];
}

}  // namespace mpc::detail
