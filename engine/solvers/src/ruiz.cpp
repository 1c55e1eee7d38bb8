#include "ruiz.hpp"

#include <algorithm>
#include <cmath>

namespace mpc::detail {
namespace {

constexpr double kScalingMin = 1e-4;  // a column norm below this leaves the column unscaled
constexpr double kScalingMax = 1e4;   // one above this is treated as this

double limit_scaling(double v) {
  if (v < kScalingMin) return 1.0;
  return std::min(v, kScalingMax);
}

}  // namespace

void ruiz_equilibrate(const SparseMatrix& P, const SparseMatrix& A, const Eigen::VectorXd& q, int iterations,
                      bool scale_cost, SparseMatrix& P_scaled, SparseMatrix& A_scaled, Eigen::VectorXd& D,
                      Eigen::VectorXd& E, double& c, Eigen::VectorXd& work) {
  // Start from the original values; D = 1, E = 1, c = 1.
  std::copy(P.valuePtr(), P.valuePtr() + P.nonZeros(), P_scaled.valuePtr());
  std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), A_scaled.valuePtr());
  D.setOnes();
  E.setOnes();
  c = 1.0;
  const int n = static_cast<int>(P.cols());
  const int m = static_cast<int>(A.rows());
  const int* p_outer = P_scaled.outerIndexPtr();
  const int* p_inner = P_scaled.innerIndexPtr();
  double* p_val = P_scaled.valuePtr();
  const int* a_outer = A_scaled.outerIndexPtr();
  const int* a_inner = A_scaled.innerIndexPtr();
  double* a_val = A_scaled.valuePtr();
  for (int pass = 0; pass < iterations; ++pass) {
    // δ_k = 1 / sqrt(‖column k of [P̄ Āᵀ; Ā 0]‖∞), P̄ mirrored from its upper triangle.
    work.setZero();
    for (int j = 0; j < n; ++j) {
      for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) {
        const double v = std::abs(p_val[p]);
        work[j] = std::max(work[j], v);
        work[p_inner[p]] = std::max(work[p_inner[p]], v);
      }
      for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
        const double v = std::abs(a_val[p]);
        work[j] = std::max(work[j], v);
        work[n + a_inner[p]] = std::max(work[n + a_inner[p]], v);
      }
    }
    for (Eigen::Index k = 0; k < work.size(); ++k) work[k] = 1.0 / std::sqrt(limit_scaling(work[k]));
    // P̄ ← δ_D P̄ δ_D, Ā ← δ_E Ā δ_D, D ← δ_D D, E ← δ_E E.
    for (int j = 0; j < n; ++j) {
      for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) p_val[p] *= work[p_inner[p]] * work[j];
      for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) a_val[p] *= work[n + a_inner[p]] * work[j];
      D[j] *= work[j];
    }
    for (int i = 0; i < m; ++i) E[i] *= work[n + i];
    if (!scale_cost) continue;
    // Cost: c ← c / max(mean_j ‖column j of P̄‖∞, ‖c D q‖∞), a zero q counting as 1.
    work.head(n).setZero();
    for (int j = 0; j < n; ++j) {
      for (int p = p_outer[j]; p < p_outer[j + 1]; ++p) {
        const double v = std::abs(p_val[p]);
        work[j] = std::max(work[j], v);
        work[p_inner[p]] = std::max(work[p_inner[p]], v);
      }
    }
    double mean_p = 0.0;
    for (int j = 0; j < n; ++j) mean_p += work[j];
    mean_p = n > 0 ? mean_p / n : 0.0;
    double norm_q = 0.0;
    for (int j = 0; j < n; ++j) norm_q = std::max(norm_q, std::abs(c * D[j] * q[j]));
    const double gamma = 1.0 / limit_scaling(std::max(mean_p, limit_scaling(norm_q)));
    for (int p = 0; p < p_outer[n]; ++p) p_val[p] *= gamma;
    c *= gamma;
  }
}

}  // namespace mpc::detail
