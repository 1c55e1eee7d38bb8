// The sparse solvers' KKT matrix pattern, products with A, termination residuals and infeasibility
// tests.
#include "sparse_kkt.hpp"

#include <cmath>

namespace mpc::detail {

void KktMatrix::build(const SparseMatrix& P_upper, const SparseMatrix& A) {
  const int n = static_cast<int>(P_upper.cols());
  const int m = static_cast<int>(A.rows());
  const int nk = n + m;
  // Column counts: strictly-upper entries of P plus a diagonal; row i of A plus a diagonal.
  std::vector<int> outer(static_cast<std::size_t>(nk) + 1, 0);
  const int* p_outer = P_upper.outerIndexPtr();
  const int* p_inner = P_upper.innerIndexPtr();
  const int* a_outer = A.outerIndexPtr();
  const int* a_inner = A.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    int c = 1;
    for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) c += p_inner[p] < j ? 1 : 0;
    outer[j + 1] = c;
  }
  for (int p = 0; p < a_outer[n]; ++p) ++outer[n + a_inner[p] + 1];
  for (int i = 0; i < m; ++i) ++outer[n + i + 1];
  for (int j = 0; j < nk; ++j) outer[j + 1] += outer[j];
  const int nnz = outer[nk];
  std::vector<int> inner(static_cast<std::size_t>(nnz), 0);
  const std::vector<double> values(static_cast<std::size_t>(nnz), 0.0);

  p_slot.assign(static_cast<std::size_t>(p_outer[n]), 0);
  p_diagonal.assign(static_cast<std::size_t>(p_outer[n]), 0);
  a_slot.assign(static_cast<std::size_t>(a_outer[n]), 0);
  diag.assign(static_cast<std::size_t>(nk), 0);
  for (int j = 0; j < n; ++j) {
    int pos = outer[j];
    const int d = outer[j + 1] - 1;  // rows are sorted, the diagonal comes last
    inner[d] = j;
    diag[j] = d;
    for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) {
      if (p_inner[p] < j) {
        inner[pos] = p_inner[p];
        p_slot[p] = pos++;
      } else {
        p_slot[p] = d;
        p_diagonal[p] = 1;
      }
    }
  }
  std::vector<int> next(outer.begin() + n, outer.end() - 1);  // column n + i of K = row i of A
  for (int j = 0; j < n; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
      const int slot = next[a_inner[p]]++;
      inner[slot] = j;
      a_slot[p] = slot;
    }
  }
  for (int i = 0; i < m; ++i) {
    const int slot = next[i];
    inner[slot] = n + i;
    diag[n + i] = slot;
  }
  K = Eigen::Map<const SparseMatrix>(nk, nk, nnz, outer.data(), inner.data(), values.data());
  K.makeCompressed();
  P_block = Eigen::Map<const SparseMatrix>(n, n, outer[n], outer.data(), inner.data(), values.data());
  P_block.makeCompressed();
}

namespace {
double inf_norm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }
}  // namespace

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

KktResiduals kkt_residuals(const Eigen::VectorXd& Ax, const Eigen::VectorXd& z, const Eigen::VectorXd& Px,
                           const Eigen::VectorXd& q, const Eigen::VectorXd& Aty, double norm_q) {
  KktResiduals r;
  r.primal = Ax.size() == 0 ? 0.0 : (Ax - z).lpNorm<Eigen::Infinity>();
  r.dual = Px.size() == 0 ? 0.0 : (Px + q + Aty).lpNorm<Eigen::Infinity>();
  r.norm_Ax = inf_norm(Ax);
  r.norm_z = inf_norm(z);
  r.norm_Px = inf_norm(Px);
  r.norm_Aty = inf_norm(Aty);
  r.norm_q = norm_q;
  return r;
}

bool farkas_test(const SparseMatrix& A, const Eigen::VectorXd& dy, double support, double eps, Eigen::VectorXd& Atdy) {
  if (!(support < -eps)) return false;
  const int* a_outer = A.outerIndexPtr();
  const int* a_inner = A.innerIndexPtr();
  const double* a_val = A.valuePtr();
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    double s = 0.0;
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) s += a_val[p] * dy[a_inner[p]];
    Atdy[j] = s;
    if (std::abs(s) > eps) return false;
  }
  return true;
}

bool unbounded_ray_test(const SparseMatrix& P_upper, const SparseMatrix& A, const Eigen::VectorXd& l,
                        const Eigen::VectorXd& u, const Eigen::VectorXd& dx, double q_dx, double eps,
                        Eigen::VectorXd& Pdx, Eigen::VectorXd& Adx) {
  if (!(q_dx < -eps)) return false;
  symmetric_upper_multiply(P_upper, dx, Pdx);
  for (Eigen::Index j = 0; j < Pdx.size(); ++j) {
    if (std::abs(Pdx[j]) > eps) return false;
  }
  const int* a_outer = A.outerIndexPtr();
  const int* a_inner = A.innerIndexPtr();
  const double* a_val = A.valuePtr();
  Adx.setZero();
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) Adx[a_inner[p]] += a_val[p] * dx[j];
  }
  for (Eigen::Index i = 0; i < Adx.size(); ++i) {
    if (u[i] < kInfinity && Adx[i] > eps) return false;
    if (l[i] > -kInfinity && Adx[i] < -eps) return false;
  }
  return true;
}

}  // namespace mpc::detail
