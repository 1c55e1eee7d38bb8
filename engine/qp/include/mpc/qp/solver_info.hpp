#pragma once
// What a solve did beyond QpResult, in each solver's own terms (QpSolver::info()), and its
// optional per-iteration record (QpSolver::record_iterations, iteration_log()).
#include <limits>
#include <utility>
#include <variant>
#include <vector>

namespace mpc {

/// ADMM (make_admm_solver): the last solve.
struct AdmmInfo {
  bool polish_attempted = false;  ///< polishing ran (polish on and the ADMM run solved)
  bool polished = false;          ///< the polished solution was taken (result x, y are it)
  int polish_factorizations = 0;  ///< polishing KKT factorizations (early and final attempts)
  int polish_reuses = 0;          ///< polishing attempts on the cached factorization (same active rows)
  int polish_corrections = 0;     ///< active-set corrections after rejected polishing points
  bool shifted_start = false;     ///< started from the previous solution shifted one stage
  int kept_rows = 0;              ///< rows in the iteration (rows free on both sides dropped)
  double rho = 0.0;               ///< ρ at the end of the solve
  int rho_updates = 0;            ///< refactorizations for a new ρ (adaptive_rho)
  bool stage_solver = false;      ///< the iteration's KKT solve ran on the stage factorization
  /// polishing factors and solves on the stage structure (stage_solver and every inequality
  /// row exactly one entry, as the MPC layout's boxes are), else on a sparse LDLᵀ
  bool polish_stage = false;
};

/// Interior point (make_ipm_solver): the last solve.
struct IpmInfo {
  int polish_attempts = 0;  ///< active-set polishing solves (stalls and the final attempt)
  bool polished = false;    ///< the returned point is a polished one
  int factor_retries = 0;   ///< refactorizations with ρ, δ × 100 after a failed factorization
  double mu = 0.0;          ///< mean complementarity s z of the last iterate
  double rho = 0.0;         ///< primal proximal weight ρ at the end
  double delta = 0.0;       ///< dual proximal weight δ at the end
};

/// Riccati interior point (make_riccati_solver): the last solve.
struct RiccatiInfo {
  int polish_attempts = 0;   ///< active-set polishing attempts (each up to three LQ solves)
  bool polished = false;     ///< the returned point is a polished one
  bool square_root = false;  ///< the last factorization used the square-root recursion
  double mu = 0.0;           ///< mean complementarity λ t of the last iterate
};

/// Active set (make_active_set_solver): the last solve.
struct ActiveSetInfo {
  int working_set_size = 0;     ///< active constraints at the end of the last solve
  int adds = 0, drops = 0;      ///< working-set changes of the last solve
  bool hot_started = false;     ///< the last solve started from a carried-over working set
  double regularization = 0.0;  ///< δ added to H's diagonal (0 when H is positive definite)
};

/// One of the above, the one of the solver that filled it.
using SolverInfo = std::variant<AdmmInfo, IpmInfo, RiccatiInfo, ActiveSetInfo>;

/// The fields of an info as (name, value) in declaration order, booleans as 0 or 1 (tables, the GUI).
std::vector<std::pair<const char*, double>> info_fields(const SolverInfo& info);

/// One iteration of a solve. A field the solver has no value for is NaN (active: −1).
struct IterationRecord {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  int iteration = 0;               ///< 0: the starting point (interior point), else after that iteration
  double primal_residual = kNone;  ///< the solver's primal residual (ADMM, IPM: ‖A x − Π(A x)‖∞)
  double dual_residual = kNone;    ///< ‖P x + q + Aᵀ y‖∞
  double gap = kNone;              ///< duality gap (interior point: IPM |xᵀPx + qᵀx + support|, Riccati tᵀλ)
  double mu = kNone;               ///< mean complementarity (interior point)
  double rho = kNone;              ///< ADMM step size ρ; IPM primal proximal weight ρ
  double step = kNone;             ///< primal step length of the step that led here (active set: t)
  double dual_step = kNone;        ///< dual step length (IPM)
  int active = -1;                 ///< constraints in the working set (active set)
  /// What else happened in this iteration ("polish", "polished", "rho", "add", "drop"; a
  /// string literal, "" for nothing).
  const char* event = "";
};

/// The per-iteration record of the last solve: room for a fixed number of records, reserved
/// before the solves (so a solve that records allocates nothing), cleared by each solve.
class IterationLog {
 public:
  /// Room for `capacity` records (allocates); 0 frees it.
  void reserve(int capacity);
  int capacity() const { return static_cast<int>(records_.size()); }
  void clear() {
    size_ = 0;
    dropped_ = 0;
  }
  /// Appends r, or counts it as dropped when the log is full. No allocation.
  void push(const IterationRecord& r) {
    if (size_ < capacity()) {
      records_[static_cast<std::size_t>(size_++)] = r;
    } else {
      ++dropped_;
    }
  }
  /// The last record's event ← e (no-op when empty).
  void mark(const char* e) {
    if (size_ > 0) records_[static_cast<std::size_t>(size_ - 1)].event = e;
  }
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  int dropped() const { return dropped_; }  ///< records beyond the capacity in the last solve
  const IterationRecord& operator[](int i) const { return records_[static_cast<std::size_t>(i)]; }
  const IterationRecord* begin() const { return records_.data(); }
  const IterationRecord* end() const { return records_.data() + size_; }

 private:
  std::vector<IterationRecord> records_;
  int size_ = 0, dropped_ = 0;
};

}  // namespace mpc
