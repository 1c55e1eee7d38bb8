// The solvers' shared bookkeeping: setup and solve status and timing, the checks of updates,
// warm starts and settings, the iteration record.
#include "solver_base.hpp"

#include <algorithm>
#include <sstream>

#include "mpc/common/error.hpp"

namespace mpc::detail {

namespace {

/// The largest record a solve reserves room for (a larger iteration limit drops the rest).
constexpr int kMaxRecords = 100000;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Throws InputError(prefix + field) unless got == expected (no allocation when it holds).
void check_size(const char* prefix, const char* field, Eigen::Index got, int expected) {
  if (got != expected) {
    throw InputError(std::string(prefix) + field,
                     "expected " + std::to_string(expected) + " entries, got " + std::to_string(got));
  }
}

}  // namespace

bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

bool all_qp_finite(const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!qp_finite(v[i])) return false;
  }
  return true;
}

bool all_qp_finite(const SparseMatrix& M) {
  const double* v = M.valuePtr();
  return std::all_of(v, v + M.nonZeros(), [](double x) { return qp_finite(x); });
}

bool all_bounds_ok(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (l.size() != u.size()) return false;
  for (Eigen::Index i = 0; i < l.size(); ++i) {
    if (!qp_bounds_ok(l[i], u[i])) return false;
  }
  return true;
}

bool same_pattern(const SparseMatrix& a, const SparseMatrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || !a.isCompressed() || !b.isCompressed() ||
      a.nonZeros() != b.nonZeros()) {
    return false;
  }
  return std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr());
}

SolverBase::SolverBase(SolverInfo info, int max_records, int n, int m)
    : n_(n), m_(m), info_(std::move(info)), max_records_(std::clamp(max_records, 0, kMaxRecords)) {
  warm_x_ = Eigen::VectorXd::Zero(n);
  warm_y_ = Eigen::VectorXd::Zero(m);
}

void SolverBase::record_iterations(bool on) {
  recording_ = on;
  log_.reserve(on ? max_records_ : 0);
}

void SolverBase::warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (!accepts_data()) return;
  check_size(name(), ".warm_start.x", x.size(), n_);
  check_size(name(), ".warm_start.y", y.size(), m_);
  warm_x_ = x;
  warm_y_ = y;
  warm_valid_ = all_finite(warm_x_) && all_finite(warm_y_);
  warm_pending_ = true;
}

bool SolverBase::begin_setup(const Qp& qp, int n, int m) {
  setup_start_ = SteadyClock::now();
  n_ = n;
  m_ = m;
  have_solution_ = false;
  warm_pending_ = false;
  q_valid_ = bounds_valid_ = matrices_valid_ = warm_valid_ = true;
  warm_x_ = Eigen::VectorXd::Zero(n);
  warm_y_ = Eigen::VectorXd::Zero(m);
  result_.iterations = 0;
  result_.x = Eigen::VectorXd::Zero(n);
  result_.y = Eigen::VectorXd::Zero(m);
  result_.objective = result_.primal_residual = result_.dual_residual = result_.solve_time = 0.0;
  result_.primal_infeasibility_certificate = Eigen::VectorXd::Zero(m);
  result_.dual_infeasibility_certificate = Eigen::VectorXd::Zero(n);
  try {
    qp.validate();
  } catch (const InputError&) {
    end_setup(SolveStatus::invalid_input);
    return false;
  }
  return true;
}

SolveStatus SolverBase::end_setup(SolveStatus status) {
  setup_status_ = status;
  result_.status = status;
  result_.setup_time = seconds_since(setup_start_);
  return status;
}

void SolverBase::check_q_size(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_size("qp", ".q", q.size(), n_);
}

void SolverBase::check_bounds_size(const Eigen::Ref<const Eigen::VectorXd>& l,
                                   const Eigen::Ref<const Eigen::VectorXd>& u) const {
  check_size("qp", ".l", l.size(), m_);
  check_size("qp", ".u", u.size(), m_);
}

bool SolverBase::take_matrix_values(const SparseMatrix& P_upper, const SparseMatrix& A, Qp& qp) {
  if (!same_pattern(P_upper, qp.P) || !same_pattern(A, qp.A)) return false;
  std::copy(P_upper.valuePtr(), P_upper.valuePtr() + P_upper.nonZeros(), qp.P.valuePtr());
  std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), qp.A.valuePtr());
  check_matrix_values(qp.P, qp.A);
  return true;
}

SolveStatus SolverBase::begin_solve() {
  solve_start_ = SteadyClock::now();
  result_.iterations = 0;
  log_.clear();
  if (!ready()) return setup_status_;
  if (!q_valid_ || !bounds_valid_ || !matrices_valid_ || !warm_valid_) {
    warm_pending_ = false;
    warm_valid_ = true;
    return SolveStatus::invalid_input;
  }
  return SolveStatus::unsolved;
}

const QpResult& SolverBase::end_early(SolveStatus status) {
  result_.status = status;
  result_.solve_time = seconds_since(solve_start_);
  return result_;
}

const QpResult& SolverBase::end_solve(SolveStatus status, int iterations) {
  result_.status = status;
  result_.iterations = iterations;
  // Reuse as the next start only an iterate that is not running off to infinity.
  have_solution_ = status == SolveStatus::solved || status == SolveStatus::solved_inaccurate ||
                   status == SolveStatus::max_iterations || status == SolveStatus::time_limit;
  result_.solve_time = seconds_since(solve_start_);
  return result_;
}

void SolverBase::clear_certificates() {
  result_.primal_infeasibility_certificate.setZero();
  result_.dual_infeasibility_certificate.setZero();
}

void SettingsCheck::require(bool ok, const char* field, const char* rule, double got) {
  if (!ok) out_.push_back(prefix_ + field + ": " + rule + ", got " + num(got));
}

void SettingsCheck::at_least(const char* field, int v, int min) {
  require(v >= min, field, ("must be >= " + std::to_string(min)).c_str(), v);
}

void SettingsCheck::fail(const char* field, const std::string& text) { out_.push_back(prefix_ + field + ": " + text); }

void throw_if_invalid(const std::vector<std::string>& messages) {
  if (messages.empty()) return;
  const std::string& first = messages.front();
  const auto colon = first.find(": ");
  std::string what = colon == std::string::npos ? first : first.substr(colon + 2);
  for (std::size_t i = 1; i < messages.size(); ++i) what += "; " + messages[i];
  throw InputError(first.substr(0, colon), what);
}

}  // namespace mpc::detail
