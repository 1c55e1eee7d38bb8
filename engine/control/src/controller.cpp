#include "mpc/control/controller.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "mpc/common/error.hpp"
#include "mpc/linalg/riccati_equations.hpp"

namespace mpc {
namespace {

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string entry(const char* matrix, int i, int j, double v) {
  return std::string(matrix) + "(" + std::to_string(i) + "," + std::to_string(j) + ") = " + number(v);
}

}  // namespace

// -----------------------------------------------------------------------------------------
// LQR gain
// -----------------------------------------------------------------------------------------

Eigen::MatrixXd lqr_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                         const Eigen::MatrixXd& R) {
  const std::string where = "controller.fallback.gain";
  const Eigen::LLT<Eigen::MatrixXd> r_llt(R);
  if (R.rows() == 0 || r_llt.info() != Eigen::Success) {
    throw InputError(where,
                     "the default (LQR) gain needs R positive definite; give the gain explicitly "
                     "(one row per input) or raise R");
  }
  const LqrSolution lqr = solve_lqr(A, B, Q, R, 1e-12, 200);
  if (!lqr.converged || !lqr.X.allFinite()) {
    throw InputError(where,
                     "the LQR Riccati equation of the MPC model did not converge ((A, B) must be "
                     "stabilizable and Q must see the unstable modes); give the gain explicitly");
  }
  return lqr.K;
}

// -----------------------------------------------------------------------------------------
// MpcController
// -----------------------------------------------------------------------------------------

MpcController::MpcController(const MpcProblem& problem, std::unique_ptr<QpSolver> solver, FallbackLaw fallback)
    : builder_(problem), solver_(std::move(solver)), fallback_(std::move(fallback)) {
  if (!solver_) throw InputError("controller.solver", "no solver given");
  const SparseLayout& L = builder_.layout();
  if (fallback_.kind == FallbackLaw::Kind::pd && (fallback_.K.rows() != L.nu || fallback_.K.cols() != L.nx)) {
    throw InputError("controller.fallback.gain", "expected a " + std::to_string(L.nu) + "x" + std::to_string(L.nx) +
                                                     " matrix (one row per input), got a " +
                                                     std::to_string(fallback_.K.rows()) + "x" +
                                                     std::to_string(fallback_.K.cols()) + " matrix");
  }
  u0_ = Eigen::VectorXd::Zero(L.nu);
  pred_x_ = Eigen::MatrixXd::Zero(L.nx, L.N + 1);
  pred_u_ = Eigen::MatrixXd::Zero(L.nu, L.N);
  e_ = Eigen::VectorXd::Zero(L.nx);
  xn_ = Eigen::VectorXd::Zero(L.nx);
  xi_ = Eigen::VectorXd::Zero(L.nx);
  setup_status_ = solver_->setup(builder_.qp());
}

void MpcController::reset() {
  have_plan_ = false;
  pred_x_.setZero();
  pred_u_.setZero();
  u0_.setZero();
}

const StepInfo& MpcController::step(const Eigen::Ref<const Eigen::VectorXd>& x_hat,
                                    const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                                    const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  const SparseLayout& L = builder_.layout();
  const auto t0 = std::chrono::steady_clock::now();
  builder_.update(planning_state(x_hat, u_ref), x_ref, u_ref);
  solver_->update_q(builder_.q());
  solver_->update_bounds(builder_.l(), builder_.u());
  const QpResult& r = solver_->solve();
  const auto t1 = std::chrono::steady_clock::now();

  info_.status = r.status;
  info_.iterations = r.iterations;
  info_.objective = r.objective;
  info_.solve_time = std::chrono::duration<double>(t1 - t0).count();
  info_.fallback =
      !is_success(r.status) || setup_status_ == SolveStatus::invalid_input || setup_status_ == SolveStatus::non_convex;
  if (!info_.fallback) {
    for (int k = 0; k <= L.N; ++k) pred_x_.col(k) = r.x.segment(L.state(k), L.nx);
    for (int k = 0; k < L.N; ++k) pred_u_.col(k) = r.x.segment(L.input(k), L.nu);
    u0_ = pred_u_.col(0);
    have_plan_ = true;
  } else {
    apply_fallback(x_hat, x_ref, u_ref);
  }
  return info_;
}

const Eigen::VectorXd& MpcController::planning_state(const Eigen::Ref<const Eigen::VectorXd>& x_hat,
                                                     const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  const Eigen::MatrixXd& hold = builder_.problem().model.hold_offset;
  xi_ = x_hat;
  if (hold.size() == 0) return xi_;
  // First-order hold: the model's state is xi = x - hold_offset u; the command about to change
  // is estimated by the last one applied (the input reference before the first step).
  if (have_plan_) {
    xi_.noalias() -= hold * u0_;
  } else {
    xi_.noalias() -= hold * u_ref.col(0);
  }
  return xi_;
}

void MpcController::apply_fallback(const Eigen::Ref<const Eigen::VectorXd>& x_hat,
                                   const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                                   const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  const SparseLayout& L = builder_.layout();
  const MpcProblem& p = builder_.problem();
  if (fallback_.kind == FallbackLaw::Kind::pd) {
    // u_k = clamp(u_ref,k − K (q_k − r_k)), q_{k+1} = A q_k + B u_k + c, from q_0 = x̂:
    // u_0 is applied, the roll-out is what the trace shows as the plan.
    pred_x_.col(0) = x_hat;
    for (int k = 0; k < L.N; ++k) {
      e_ = pred_x_.col(k) - x_ref.col(k);
      pred_u_.col(k).noalias() = -fallback_.K * e_;
      pred_u_.col(k) += u_ref.col(k);
      pred_u_.col(k) = pred_u_.col(k).cwiseMax(p.u_min).cwiseMin(p.u_max);
      xn_.noalias() = p.model.A * pred_x_.col(k);
      xn_.noalias() += p.model.B * pred_u_.col(k);
      xn_ += p.model.c;
      pred_x_.col(k + 1) = xn_;
    }
    u0_ = pred_u_.col(0);
    return;
  }
  // Previous plan shifted by one step (its second input), clamped to the bounds.
  if (have_plan_ && L.N > 1) {
    for (int k = 0; k + 1 < L.N; ++k) pred_u_.col(k) = pred_u_.col(k + 1);
    u0_ = pred_u_.col(0);
  } else {
    u0_.setZero();
  }
  u0_ = u0_.cwiseMax(p.u_min).cwiseMin(p.u_max);
}

// -----------------------------------------------------------------------------------------
// Decoupled subsystems
// -----------------------------------------------------------------------------------------

std::vector<SubProblem> decouple_problem(const MpcProblem& p, const std::vector<SubsystemIndices>& subsystems) {
  const std::string where = "controller.decoupled";
  const int nx = p.nx(), nu = p.nu();
  if (subsystems.empty()) throw InputError(where, "the model declares no decoupled subsystems; set decoupled: false");
  std::vector<int> state_part(static_cast<std::size_t>(nx), -1), input_part(static_cast<std::size_t>(nu), -1);
  for (std::size_t s = 0; s < subsystems.size(); ++s) {
    const SubsystemIndices& sub = subsystems[s];
    if (sub.states.empty() || sub.inputs.empty()) {
      throw InputError(where, "the model's subsystem '" + sub.name + "' has no " +
                                  (sub.states.empty() ? "state" : "input") + "; it cannot have its own MPC");
    }
    for (const auto& [indices, part, n, what] :
         {std::tuple{&sub.states, &state_part, nx, "state"}, std::tuple{&sub.inputs, &input_part, nu, "input"}}) {
      for (const int i : *indices) {
        if (i < 0 || i >= n) {
          throw InputError(where, "the model's subsystem '" + sub.name + "' names " + what + " index " +
                                      std::to_string(i) + ", out of range 0.." + std::to_string(n - 1));
        }
        int& owner = (*part)[static_cast<std::size_t>(i)];
        if (owner >= 0) {
          throw InputError(where, std::string("the model's subsystems '") +
                                      subsystems[static_cast<std::size_t>(owner)].name + "' and '" + sub.name +
                                      "' share " + what + " " + std::to_string(i));
        }
        owner = static_cast<int>(s);
      }
    }
  }
  for (int i = 0; i < nx; ++i)
    if (state_part[static_cast<std::size_t>(i)] < 0)
      throw InputError(where, "state " + std::to_string(i) + " belongs to none of the model's subsystems");
  for (int i = 0; i < nu; ++i)
    if (input_part[static_cast<std::size_t>(i)] < 0)
      throw InputError(where, "input " + std::to_string(i) + " belongs to none of the model's subsystems");

  constexpr double kTol = 1e-12;
  const auto sp = [&](int i) { return state_part[static_cast<std::size_t>(i)]; };
  const auto ip = [&](int i) { return input_part[static_cast<std::size_t>(i)]; };
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < nx; ++j) {
      if (sp(i) != sp(j) && std::abs(p.model.A(i, j)) > kTol)
        throw InputError(where, "the model's subsystems are coupled through " + entry("A", i, j, p.model.A(i, j)));
    }
    for (int j = 0; j < nu; ++j) {
      if (sp(i) != ip(j) && std::abs(p.model.B(i, j)) > kTol)
        throw InputError(where, "the model's subsystems are coupled through " + entry("B", i, j, p.model.B(i, j)));
    }
  }
  const auto weights = [&](const char* name, const Eigen::MatrixXd& W, const std::function<int(int)>& part) {
    for (Eigen::Index i = 0; i < W.rows(); ++i)
      for (Eigen::Index j = 0; j < W.cols(); ++j)
        if (part(static_cast<int>(i)) != part(static_cast<int>(j)) && W(i, j) != 0.0)
          throw InputError(where, entry(name, static_cast<int>(i), static_cast<int>(j), W(i, j)) +
                                      " couples the subsystems '" +
                                      subsystems[static_cast<std::size_t>(part(static_cast<int>(i)))].name + "' and '" +
                                      subsystems[static_cast<std::size_t>(part(static_cast<int>(j)))].name +
                                      "'; make " + name + " block diagonal along them");
  };
  weights("Q", p.Q, sp);
  weights("QN", p.QN, sp);
  weights("R", p.R, ip);

  std::vector<SubProblem> out;
  for (const SubsystemIndices& sub : subsystems) {
    SubProblem sp_out;
    sp_out.name = sub.name;
    sp_out.states = sub.states;
    sp_out.inputs = sub.inputs;
    MpcProblem& q = sp_out.problem;
    q.model.A = p.model.A(sub.states, sub.states);
    q.model.B = p.model.B(sub.states, sub.inputs);
    q.model.c = p.model.c(sub.states);
    q.model.dt = p.model.dt;
    for (const int i : sub.states)
      if (static_cast<std::size_t>(i) < p.model.state_names.size())
        q.model.state_names.push_back(p.model.state_names[static_cast<std::size_t>(i)]);
    for (const int i : sub.inputs)
      if (static_cast<std::size_t>(i) < p.model.input_names.size())
        q.model.input_names.push_back(p.model.input_names[static_cast<std::size_t>(i)]);
    q.horizon = p.horizon;
    q.Q = p.Q(sub.states, sub.states);
    q.QN = p.QN(sub.states, sub.states);
    q.R = p.R(sub.inputs, sub.inputs);
    q.x_min = p.x_min(sub.states);
    q.x_max = p.x_max(sub.states);
    q.u_min = p.u_min(sub.inputs);
    q.u_max = p.u_max(sub.inputs);
    q.validate();
    out.push_back(std::move(sp_out));
  }
  return out;
}

DecoupledController::DecoupledController(const MpcProblem& problem, std::vector<SubProblem> parts,
                                         const std::function<std::unique_ptr<QpSolver>(const MpcProblem&)>& make,
                                         const FallbackLaw& fallback)
    : sub_(std::move(parts)) {
  const int nx = problem.nx(), nu = problem.nu(), N = problem.horizon;
  ctl_.reserve(sub_.size());
  for (const SubProblem& s : sub_) {
    FallbackLaw f;
    f.kind = fallback.kind;
    if (fallback.K.size() > 0) f.K = fallback.K(s.inputs, s.states);
    ctl_.emplace_back(s.problem, make(s.problem), std::move(f));
    const auto n = static_cast<Eigen::Index>(s.states.size()), m = static_cast<Eigen::Index>(s.inputs.size());
    xh_.emplace_back(Eigen::VectorXd::Zero(n));
    xr_.emplace_back(Eigen::MatrixXd::Zero(n, N + 1));
    ur_.emplace_back(Eigen::MatrixXd::Zero(m, N));
  }
  u0_ = Eigen::VectorXd::Zero(nu);
  pred_x_ = Eigen::MatrixXd::Zero(nx, N + 1);
  pred_u_ = Eigen::MatrixXd::Zero(nu, N);
}

void DecoupledController::reset() {
  for (MpcController& c : ctl_) c.reset();
  u0_.setZero();
  pred_x_.setZero();
  pred_u_.setZero();
}

const StepInfo& DecoupledController::step(const Eigen::Ref<const Eigen::VectorXd>& x_hat,
                                          const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                                          const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  info_ = StepInfo{};
  info_.status = SolveStatus::solved;
  bool inaccurate = false, failed = false;
  for (std::size_t j = 0; j < ctl_.size(); ++j) {
    const SubProblem& s = sub_[j];
    for (std::size_t i = 0; i < s.states.size(); ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      xh_[j](r) = x_hat(s.states[i]);
      xr_[j].row(r) = x_ref.row(s.states[i]);
    }
    for (std::size_t i = 0; i < s.inputs.size(); ++i) ur_[j].row(static_cast<Eigen::Index>(i)) = u_ref.row(s.inputs[i]);
    const StepInfo& si = ctl_[j].step(xh_[j], xr_[j], ur_[j]);
    info_.iterations += si.iterations;
    info_.solve_time += si.solve_time;
    info_.objective += si.objective;
    info_.fallback = info_.fallback || si.fallback;
    if (!is_success(si.status) && !failed) {
      info_.status = si.status;
      failed = true;
    }
    inaccurate = inaccurate || si.status == SolveStatus::solved_inaccurate;
    const MpcController& c = ctl_[j];
    for (std::size_t i = 0; i < s.states.size(); ++i)
      pred_x_.row(s.states[i]) = c.predicted_states().row(static_cast<Eigen::Index>(i));
    for (std::size_t i = 0; i < s.inputs.size(); ++i) {
      pred_u_.row(s.inputs[i]) = c.predicted_inputs().row(static_cast<Eigen::Index>(i));
      u0_(s.inputs[i]) = c.u0()(static_cast<Eigen::Index>(i));
    }
  }
  if (!failed && inaccurate) info_.status = SolveStatus::solved_inaccurate;
  return info_;
}

}  // namespace mpc
