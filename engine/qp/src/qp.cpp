// The standard-form QP: validation, objective, P x with P stored as its upper triangle; the
// iteration log of the solver interface.
#include "mpc/qp/qp.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "mpc/common/error.hpp"

namespace mpc {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string entry(int i, int j) {
  std::string s = "(";  // appended, not "(" + ...: GCC 12's -Wrestrict misfires on that (bug 105329)
  s += std::to_string(i);
  s += ", ";
  s += std::to_string(j);
  return s + ")";
}

/// Throws InputError(field) unless v is qp_finite, naming the entry `which`.
void check_coefficient(double v, const char* field, const std::string& which) {
  if (qp_finite(v)) return;
  if (!std::isfinite(v)) throw InputError(field, "entry " + which + " is not finite (" + num(v) + ")");
  throw InputError(field, "entry " + which + " is " + num(v) + ": coefficients must be below " + num(kInfinity) +
                              " in magnitude (" + num(kInfinity) + " and beyond is infinite)");
}

/// Compressed, sorted unique row indices, qp_finite values; upper triangular if `upper`.
void check_csc(const SparseMatrix& M, const char* field, bool upper) {
  if (!M.isCompressed()) throw InputError(field, "must be compressed (call makeCompressed())");
  const int* outer = M.outerIndexPtr();
  const int* inner = M.innerIndexPtr();
  const double* values = M.valuePtr();
  for (int j = 0; j < M.cols(); ++j) {
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      const int i = inner[p];
      if (upper && i > j)
        throw InputError(field, "must be upper triangular: entry " + entry(i, j) + " is below the diagonal");
      if (p > outer[j] && i <= inner[p - 1]) {
        throw InputError(field, "row indices of column " + std::to_string(j) + " must be sorted and unique");
      }
      check_coefficient(values[p], field, entry(i, j));
    }
  }
}

/// Throws InputError("qp.l" or "qp.u") unless (lo, hi) of row i is qp_bounds_ok.
void check_bounds(double lo, double hi, int i) {
  if (qp_bounds_ok(lo, hi)) return;
  const std::string row = std::to_string(i);
  if (std::isnan(lo)) throw InputError("qp.l", "entry " + row + " is NaN");
  if (std::isnan(hi)) throw InputError("qp.u", "entry " + row + " is NaN");
  if (lo >= kInfinity) throw InputError("qp.l", "entry " + row + " is +infinite (" + num(lo) + ")");
  if (hi <= -kInfinity) throw InputError("qp.u", "entry " + row + " is -infinite (" + num(hi) + ")");
  throw InputError("qp.l", "l(" + row + ") = " + num(lo) + " exceeds u(" + row + ") = " + num(hi));
}

}  // namespace

void Qp::validate() const {
  if (P.rows() != P.cols()) {
    throw InputError("qp.P", "must be square, got " + std::to_string(P.rows()) + " x " + std::to_string(P.cols()));
  }
  const int nn = n();
  const int mm = m();
  check_csc(P, "qp.P", true);
  if (q.size() != nn)
    throw InputError("qp.q", "expected " + std::to_string(nn) + " entries, got " + std::to_string(q.size()));
  for (int i = 0; i < nn; ++i) check_coefficient(q[i], "qp.q", std::to_string(i));
  if (A.cols() != nn)
    throw InputError("qp.A", "expected " + std::to_string(nn) + " columns, got " + std::to_string(A.cols()));
  check_csc(A, "qp.A", false);
  if (l.size() != mm)
    throw InputError("qp.l", "expected " + std::to_string(mm) + " entries, got " + std::to_string(l.size()));
  if (u.size() != mm)
    throw InputError("qp.u", "expected " + std::to_string(mm) + " entries, got " + std::to_string(u.size()));
  for (int i = 0; i < mm; ++i) check_bounds(l[i], u[i], i);
}

double Qp::objective(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  // ½ xᵀ P x = Σ_j ½ P_jj x_j² + Σ_{i<j} P_ij x_i x_j  (upper triangle, each off-diagonal once).
  const int* outer = P.outerIndexPtr();
  const int* inner = P.innerIndexPtr();
  const double* values = P.valuePtr();
  const int* nnz = P.innerNonZeroPtr();  // null when compressed
  double quad = 0.0;
  for (int j = 0; j < P.cols(); ++j) {
    const int end = nnz ? outer[j] + nnz[j] : outer[j + 1];
    for (int p = outer[j]; p < end; ++p) {
      const int i = inner[p];
      quad += (i == j ? 0.5 : 1.0) * values[p] * x[i] * x[j];
    }
  }
  return quad + q.dot(x);
}

void symmetric_upper_multiply(const SparseMatrix& P_upper, const Eigen::Ref<const Eigen::VectorXd>& x,
                              Eigen::Ref<Eigen::VectorXd> y) {
  if (x.size() != P_upper.cols() || y.size() != P_upper.rows()) {
    throw InputError("symmetric_upper_multiply", "size mismatch: P is " + std::to_string(P_upper.rows()) + " x " +
                                                     std::to_string(P_upper.cols()) + ", x has " +
                                                     std::to_string(x.size()) + ", y has " + std::to_string(y.size()));
  }
  // y_i = Σ_j P_ij x_j with P_ji = P_ij mirrored from the stored upper entries (i ≤ j).
  const int* outer = P_upper.outerIndexPtr();
  const int* inner = P_upper.innerIndexPtr();
  const double* values = P_upper.valuePtr();
  const int* nnz = P_upper.innerNonZeroPtr();
  y.setZero();
  for (int j = 0; j < P_upper.cols(); ++j) {
    const int end = nnz ? outer[j] + nnz[j] : outer[j + 1];
    const double xj = x[j];
    double yj = 0.0;
    for (int p = outer[j]; p < end; ++p) {
      const int i = inner[p];
      const double v = values[p];
      y[i] += v * xj;
      if (i != j) yj += v * x[i];
    }
    y[j] += yj;
  }
}

const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::solved:
      return "solved";
    case SolveStatus::solved_inaccurate:
      return "solved_inaccurate";
    case SolveStatus::max_iterations:
      return "max_iterations";
    case SolveStatus::time_limit:
      return "time_limit";
    case SolveStatus::primal_infeasible:
      return "primal_infeasible";
    case SolveStatus::dual_infeasible:
      return "dual_infeasible";
    case SolveStatus::non_convex:
      return "non_convex";
    case SolveStatus::invalid_input:
      return "invalid_input";
    case SolveStatus::unsolved:
      return "unsolved";
  }
  return "unknown";
}

bool is_success(SolveStatus s) { return s == SolveStatus::solved || s == SolveStatus::solved_inaccurate; }

std::vector<std::pair<const char*, double>> info_fields(const SolverInfo& info) {
  auto b = [](bool v) { return v ? 1.0 : 0.0; };
  if (const auto* a = std::get_if<AdmmInfo>(&info)) {
    return {{"polish_attempted", b(a->polish_attempted)},
            {"polished", b(a->polished)},
            {"polish_factorizations", a->polish_factorizations},
            {"polish_reuses", a->polish_reuses},
            {"polish_corrections", a->polish_corrections},
            {"shifted_start", b(a->shifted_start)},
            {"kept_rows", a->kept_rows},
            {"rho", a->rho},
            {"rho_updates", a->rho_updates},
            {"stage_solver", b(a->stage_solver)},
            {"polish_stage", b(a->polish_stage)}};
  }
  if (const auto* i = std::get_if<IpmInfo>(&info)) {
    return {{"polish_attempts", i->polish_attempts},
            {"polished", b(i->polished)},
            {"factor_retries", i->factor_retries},
            {"mu", i->mu},
            {"rho", i->rho},
            {"delta", i->delta}};
  }
  if (const auto* r = std::get_if<RiccatiInfo>(&info)) {
    return {{"polish_attempts", r->polish_attempts},
            {"polished", b(r->polished)},
            {"square_root", b(r->square_root)},
            {"mu", r->mu}};
  }
  const auto& s = std::get<ActiveSetInfo>(info);
  return {{"working_set_size", s.working_set_size},
          {"adds", s.adds},
          {"drops", s.drops},
          {"hot_started", b(s.hot_started)},
          {"regularization", s.regularization}};
}

void IterationLog::reserve(int capacity) {
  records_.assign(static_cast<std::size_t>(std::max(capacity, 0)), IterationRecord{});
  records_.shrink_to_fit();
  clear();
}

}  // namespace mpc
