// What a model and its tuning promise before a run (model_check.hpp).
#include "mpc/sim/model_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mpc/sim/loop_estimator.hpp"
#include "mpc/sim/scenario.hpp"

namespace mpc {

namespace {

// -----------------------------------------------------------------------------------------
// [SECTION] Linear algebra: ranges, the reachable subspace, hidden modes
// -----------------------------------------------------------------------------------------

using Eigen::MatrixXd;
using Eigen::VectorXd;
using cplx = std::complex<double>;

/// Orthonormal basis of the span of M's columns: its left singular vectors above `threshold`.
MatrixXd range_basis(const MatrixXd& M, double threshold, Eigen::Index max_cols) {
  if (M.rows() == 0 || M.cols() == 0) return MatrixXd(M.rows(), 0);
  const Eigen::JacobiSVD<MatrixXd> svd(M, Eigen::ComputeThinU);
  Eigen::Index r = 0;
  while (r < svd.singularValues().size() && r < max_cols && svd.singularValues()(r) > threshold) ++r;
  return svd.matrixU().leftCols(r);
}

/// Orthonormal basis of the reachable subspace of (A, B): the orthogonal staircase. Each block
/// is the part of (A − sI) times the last block orthogonal to everything so far; its rank is
/// decided relative to ‖A − sI‖ (the shift keeps a sampled A ≈ I from hiding its digits).
MatrixXd reachable_basis(const MatrixXd& A, const MatrixXd& B, double tol) {
  const Eigen::Index n = A.rows();
  const double shift = n > 0 ? A.trace() / static_cast<double>(n) : 0.0;
  const MatrixXd As = A - shift * MatrixXd::Identity(n, n);
  MatrixXd V = range_basis(B, tol * B.norm(), n);
  MatrixXd block = V;
  while (V.cols() < n && block.cols() > 0) {
    MatrixXd W = As * block;
    for (int pass = 0; pass < 2; ++pass) W -= V * (V.transpose() * W);  // twice: orthogonal to rounding
    block = range_basis(W, tol * As.norm(), n - V.cols());
    V.conservativeResize(n, V.cols() + block.cols());
    V.rightCols(block.cols()) = block;
  }
  return V;
}

/// Orthonormal basis of the orthogonal complement of V's columns (n x (n − r)).
MatrixXd complement(const MatrixXd& V) {
  const Eigen::Index n = V.rows(), r = V.cols();
  if (r == 0) return MatrixXd::Identity(n, n);
  const Eigen::HouseholderQR<MatrixXd> qr(V);
  const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(n, n);
  return Q.rightCols(n - r);
}

/// Names of the states where v is largest: entries of at least 0.05 of the largest (a rate is
/// |λ| times its state's entry, so both show), at most 3.
std::vector<std::string> dominant_states(const Eigen::VectorXcd& v, const std::vector<std::string>& names) {
  const Eigen::VectorXd mag = v.cwiseAbs();
  std::vector<int> idx(static_cast<std::size_t>(mag.size()));
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return mag(a) > mag(b); });
  std::vector<std::string> out;
  const double top = mag.size() > 0 ? mag.maxCoeff() : 0.0;
  for (int i : idx) {
    if (out.size() == 3 || !(mag(i) >= 0.05 * top) || top == 0.0) break;
    out.push_back(names[static_cast<std::size_t>(i)]);
  }
  return out;
}

/// The modes of A on the complement W of an invariant-or-reachable subspace: W'AW's eigenvalues
/// with the eigenvector mapped back (left ones for the uncontrollable part, right ones for the
/// unobservable part, which is A-invariant).
std::vector<HiddenMode> hidden_modes(const MatrixXd& A, const MatrixXd& W, bool left,
                                     const std::vector<std::string>& names) {
  std::vector<HiddenMode> out;
  if (W.cols() == 0) return out;
  const MatrixXd A22 = W.transpose() * A * W;
  const Eigen::EigenSolver<MatrixXd> es(left ? MatrixXd(A22.transpose()) : A22);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    HiddenMode m;
    m.eigenvalue = es.eigenvalues()(i);
    m.stable = std::abs(m.eigenvalue) < 1.0 - 1e-9;
    const Eigen::VectorXcd v = W.cast<cplx>() * es.eigenvectors().col(i);
    m.states = dominant_states(v, names);
    out.push_back(std::move(m));
  }
  return out;
}

/// λ_d that `method` makes of a continuous eigenvalue λ at dt.
cplx sampled(cplx lambda, double dt, const std::string& method) {
  const cplx h = lambda * dt;
  if (method == "euler") return 1.0 + h;
  if (method == "tustin") return (1.0 + h / 2.0) / (1.0 - h / 2.0);
  return std::exp(h);  // zoh, foh
}

// -----------------------------------------------------------------------------------------
// [SECTION] Steady states
// -----------------------------------------------------------------------------------------

/// Pseudo-inverse dropping singular values at or below rel · σ_max.
MatrixXd pinv(const MatrixXd& M, double rel, Eigen::Index* rank = nullptr, MatrixXd* null_space = nullptr) {
  const Eigen::JacobiSVD<MatrixXd> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const VectorXd& s = svd.singularValues();
  const double thr = s.size() > 0 ? rel * s(0) : 0.0;
  Eigen::Index r = 0;
  while (r < s.size() && s(r) > thr) ++r;
  if (rank) *rank = r;
  if (null_space) *null_space = svd.matrixV().rightCols(M.cols() - r);
  return svd.matrixV().leftCols(r) * s.head(r).cwiseInverse().asDiagonal() * svd.matrixU().leftCols(r).transpose();
}

/// The steady states z = (x_s, u_s) of x = A x + B u + c as an affine function of the
/// reference: first the tracked states matched in weighted least squares, then, among the
/// minimisers, the point closest to (r, u_ref).
class SteadyStateFit {
 public:
  SteadyStateFit(const LinearModel& m, const std::vector<int>& tracked, const VectorXd& weights)
      : nx_(m.nx()), tracked_(tracked), w_(weights) {
    const Eigen::Index n = nx_ + m.nu();
    MatrixXd M(nx_, n);
    M << m.A - MatrixXd::Identity(nx_, nx_), m.B;
    const VectorXd c = m.c.size() == nx_ ? m.c : VectorXd::Zero(nx_);
    MatrixXd N;
    Eigen::Index rank = 0;
    z_p_ = pinv(M, 1e-12, &rank, &N) * (-c);
    residual_ = (M * z_p_ + c).norm();
    exists_ = residual_ <= 1e-9 * (c.norm() + M.norm() * z_p_.norm()) + 1e-300;
    N_ = N;
    MatrixXd E = MatrixXd::Zero(static_cast<Eigen::Index>(tracked_.size()), n);
    for (std::size_t i = 0; i < tracked_.size(); ++i)
      E(static_cast<Eigen::Index>(i), tracked_[i]) = w_(static_cast<Eigen::Index>(i));
    E_ = E;
    MatrixXd N2 = MatrixXd::Identity(N_.cols(), N_.cols());  // with nothing tracked every steady state fits
    G_pinv_ = MatrixXd::Zero(N_.cols(), E.rows());
    if (N_.cols() > 0 && E.rows() > 0) G_pinv_ = pinv(E * N_, 1e-10, nullptr, &N2);
    P_ = N_ * N2;
  }
  bool exists() const { return exists_; }
  double residual() const { return residual_; }
  /// z = (x_s, u_s) for the reference (r, u_ref).
  void solve(const VectorXd& r, const VectorXd& u_ref, VectorXd& z) const {
    VectorXd h(static_cast<Eigen::Index>(tracked_.size()));
    for (std::size_t i = 0; i < tracked_.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      h(k) = w_(k) * r(tracked_[i]);
    }
    z = z_p_;
    if (N_.cols() > 0) z += N_ * (G_pinv_ * (h - E_ * z_p_));
    VectorXd z_ref(z.size());
    z_ref << r, u_ref;
    z += P_ * (P_.transpose() * (z_ref - z));
  }

 private:
  Eigen::Index nx_;
  std::vector<int> tracked_;
  VectorXd w_;
  VectorXd z_p_;
  MatrixXd N_, E_, G_pinv_, P_;
  double residual_ = 0.0;
  bool exists_ = true;
};

bool past(double v, double bound, bool above) {
  const double tol = 1e-6 * (1.0 + std::abs(bound));
  return above ? v > bound + tol : v < bound - tol;
}

/// Every control step's reference: the steady state it asks for, its bounds and its misses.
void check_steady_states(const Scenario& s, ModelReport& r) {
  const MpcProblem& p = s.problem;
  const int nx = p.nx(), nu = p.nu();
  const Eigen::VectorXd qd = p.Q.diagonal().cwiseMax(0.0).norm() > 0 ? p.Q.diagonal() : p.QN.diagonal();
  std::vector<int> tracked;
  VectorXd w(nx);
  for (int i = 0; i < nx; ++i)
    if (qd(i) > 0) {
      w(static_cast<Eigen::Index>(tracked.size())) = std::sqrt(qd(i));
      tracked.push_back(i);
      r.tracked.push_back(r.state_names[static_cast<std::size_t>(i)]);
    }
  w.conservativeResize(static_cast<Eigen::Index>(tracked.size()));
  const SteadyStateFit fit(p.model, tracked, w);
  r.steady_state_exists = fit.exists();
  const int steps = std::max(1, static_cast<int>(std::llround(s.simulation.duration / p.model.dt)));
  r.steady_state_samples = steps;
  if (!fit.exists()) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "no steady state: x = A_d x + B_d u + c has no solution (residual %.3g); the inputs cannot "
                  "balance the affine term c, so no reference can be held",
                  fit.residual());
    r.findings.push_back({Severity::warning, "steady_state", buf});
    return;
  }

  const auto ref = make_scenario_reference(s);
  VectorXd x_r(nx), u_r(nu), x_next(nx), u_next(nu), z;
  r.steady_input_min = VectorXd::Constant(nu, std::numeric_limits<double>::infinity());
  r.steady_input_max = VectorXd::Constant(nu, -std::numeric_limits<double>::infinity());
  std::vector<SteadyStateBoundIssue> issues;  // in order of first appearance
  std::vector<SteadyStateMiss> misses;
  const auto bound_issue = [&](const std::string& name, bool input, bool above, double bound, double t, double v) {
    for (auto& b : issues)
      if (b.signal == name && b.input == input && b.above == above) {
        ++b.samples;
        if (std::abs(v - bound) > std::abs(b.worst_value - bound)) {
          b.worst_value = v;
          b.worst_time = t;
        }
        return;
      }
    issues.push_back({name, input, above, bound, t, v, t, v, 1});
  };
  const double dt = p.model.dt;
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt, t_next = k + 1 < steps ? t + dt : t - dt;  // a neighbour: does it hold still?
    ref->state(t, x_r);
    ref->input(t, u_r);
    ref->state(t_next, x_next);
    ref->input(t_next, u_next);
    const double scale = 1.0 + std::max(x_r.cwiseAbs().maxCoeff(), nu > 0 ? u_r.cwiseAbs().maxCoeff() : 0.0);
    const bool held = (x_next - x_r).cwiseAbs().maxCoeff() <= 1e-9 * scale &&
                      (nu == 0 || (u_next - u_r).cwiseAbs().maxCoeff() <= 1e-9 * scale);
    fit.solve(x_r, u_r, z);
    for (int i = 0; i < nx; ++i) {
      const std::string& name = r.state_names[static_cast<std::size_t>(i)];
      if (past(z(i), p.x_max(i), true)) bound_issue(name, false, true, p.x_max(i), t, z(i));
      if (past(z(i), p.x_min(i), false)) bound_issue(name, false, false, p.x_min(i), t, z(i));
    }
    for (int j = 0; j < nu; ++j) {
      const double v = z(nx + j);
      const std::string& name = r.input_names[static_cast<std::size_t>(j)];
      r.steady_input_min(j) = std::min(r.steady_input_min(j), v);
      r.steady_input_max(j) = std::max(r.steady_input_max(j), v);
      if (past(v, p.u_max(j), true)) bound_issue(name, true, true, p.u_max(j), t, v);
      if (past(v, p.u_min(j), false)) bound_issue(name, true, false, p.u_min(j), t, v);
    }
    for (int i : tracked) {
      const double miss = std::abs(z(i) - x_r(i));
      if (!(miss > 1e-6 * (1.0 + std::abs(x_r(i))))) continue;
      const std::string& name = r.state_names[static_cast<std::size_t>(i)];
      auto it = std::find_if(misses.begin(), misses.end(), [&](const SteadyStateMiss& m) { return m.state == name; });
      if (it == misses.end()) {
        misses.push_back({name, t, x_r(i), z(i), 0.0, 0, 0});
        it = misses.end() - 1;
      }
      it->max_miss = std::max(it->max_miss, miss);
      ++it->samples;
      if (held) ++it->held_samples;
    }
  }
  r.out_of_bounds = issues;
  r.misses = misses;
}

// -----------------------------------------------------------------------------------------
// [SECTION] Formatting
// -----------------------------------------------------------------------------------------

/// 4 significant digits; rounding noise (|v| < 1e-12) is 0.
std::string num(double v) {
  if (std::abs(v) < 1e-12) v = 0.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string with_unit(double v, const std::string& unit) { return unit.empty() ? num(v) : num(v) + " " + unit; }

std::string complex_text(cplx z) {
  if (std::abs(z.imag()) <= 1e-12 * std::max(1.0, std::abs(z))) return num(z.real());
  return num(z.real()) + (z.imag() < 0 ? "-" : "+") + num(std::abs(z.imag())) + "i";
}

/// s padded with spaces to `width` characters (UTF-8: λ is one).
std::string pad(const std::string& s, std::size_t width) {
  std::size_t chars = 0;
  for (const char ch : s) chars += (static_cast<unsigned char>(ch) & 0xC0) != 0x80 ? 1 : 0;
  return s + std::string(width > chars ? width - chars : 0, ' ');
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string interval(double lo, double hi, const std::string& unit) {
  std::string out = "[";
  out += num(lo);
  out += ", ";
  out += num(hi);
  out += "]";
  if (!unit.empty()) out += " " + unit;
  return out;
}

/// "λ_d = 0.37 on T; λ_d = 1 on p", each tagged with whether it decays when the modes differ.
std::string modes_text(const std::vector<HiddenMode>& modes) {
  const bool mixed =
      std::any_of(modes.begin(), modes.end(), [&](const HiddenMode& m) { return m.stable != modes.front().stable; });
  std::string out;
  for (const HiddenMode& m : modes) {
    out += (out.empty() ? "" : "; ") + std::string("λ_d = ") + complex_text(m.eigenvalue);
    if (!m.states.empty()) out += " on " + join(m.states);
    if (mixed) out += m.stable ? " (decays by itself)" : " (does not decay)";
  }
  return out;
}

std::string unit_of(const ModelReport& r, const std::string& name, bool input) {
  const auto& names = input ? r.input_names : r.state_names;
  const auto& units = input ? r.input_units : r.state_units;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name && i < units.size()) return units[i];
  return "";
}

// -----------------------------------------------------------------------------------------
// [SECTION] Findings
// -----------------------------------------------------------------------------------------

void mode_findings(ModelReport& r) {
  int unstable = 0, marginal = 0;
  std::vector<std::string> unstable_text;
  for (Eigen::Index i = 0; i < r.discrete_eigenvalues.size(); ++i) {
    const double a = std::abs(r.discrete_eigenvalues(i));
    if (a > 1.0 + 1e-9) {
      ++unstable;
      std::string t = r.has_continuous ? complex_text(r.continuous_eigenvalues(i)) + " 1/s"
                                       : "λ_d = " + complex_text(r.discrete_eigenvalues(i));
      const auto& on = r.mode_states[static_cast<std::size_t>(i)];
      if (!on.empty()) t += " on " + join(on);
      unstable_text.push_back(t);
    } else if (a >= 1.0 - 1e-9) {
      ++marginal;
    }
  }
  const int stable = r.nx - unstable - marginal;
  std::string msg = "open loop: " + std::to_string(unstable) + " unstable, " + std::to_string(marginal) +
                    " on the stability boundary (integrators, undamped oscillations), " + std::to_string(stable) +
                    " stable mode" + (stable == 1 ? "" : "s");
  if (unstable > 0)
    msg += "; unstable: " + join(unstable_text) +
           (unstable == 1 ? " (the controller must stabilise it)" : " (the controller must stabilise them)");
  r.findings.push_back({Severity::info, "modes", msg});
}

void rank_findings(ModelReport& r, bool estimator) {
  const std::string n = std::to_string(r.nx);
  if (r.controllability_rank == r.nx) {
    r.findings.push_back({Severity::info, "controllability", "(A_d, B_d) is controllable: rank " + n + " of " + n});
  } else {
    const bool stabilisable =
        std::all_of(r.uncontrollable.begin(), r.uncontrollable.end(), [](const HiddenMode& m) { return m.stable; });
    const bool one = r.uncontrollable.size() == 1;
    r.findings.push_back(
        {Severity::warning, "controllability",
         "(A_d, B_d) has rank " + std::to_string(r.controllability_rank) + " of " + n + ": no input moves " +
             modes_text(r.uncontrollable) + ". " +
             (stabilisable
                  ? std::string(one ? "It decays by itself" : "They decay by themselves") +
                        " (the pair is stabilisable), but no reference on " + (one ? "it" : "them") + " can be tracked."
                  : std::string("The MPC can neither stabilise nor steer ") + (one ? "it" : "them") +
                        ": check B (an entry missing?) and the states.")});
  }
  if (!estimator) {
    r.findings.push_back({Severity::info, "observability",
                          "no estimator: the controller sees every state (rank " +
                              std::to_string(r.observability_rank) + " of " + n + " with all states measured)"});
  } else if (r.observability_rank == r.nx) {
    r.findings.push_back({Severity::info, "observability",
                          "(A_d, C) with " + join(r.measured) + " measured is observable: rank " + n + " of " + n});
  } else {
    const bool detectable =
        std::all_of(r.unobservable.begin(), r.unobservable.end(), [](const HiddenMode& m) { return m.stable; });
    const bool one = r.unobservable.size() == 1;
    r.findings.push_back({Severity::warning, "observability",
                          "(A_d, C) with " + join(r.measured) + " measured has rank " +
                              std::to_string(r.observability_rank) + " of " + n + ": the measurements do not see " +
                              modes_text(r.unobservable) + ". " +
                              (detectable ? std::string(one ? "It decays by itself" : "They decay by themselves") +
                                                " (the pair is detectable), but the estimate of " +
                                                (one ? "it" : "them") + " only follows the model."
                                          : std::string("The estimate of ") + (one ? "it" : "them") +
                                                " drifts: measure one of those states (estimator.measured).")});
  }
}

void sampling_findings(ModelReport& r) {
  if (!r.has_continuous) {
    r.findings.push_back(
        {Severity::info, "sampling",
         "discrete-time model given at dt = " + num(r.dt) + " s: the MPC and the simulator use it as it is"});
    return;
  }
  if (r.fastest_mode == 0.0) {
    r.findings.push_back({Severity::info, "sampling",
                          "every continuous mode is at 0 1/s (integrators): the model's own modes set no limit on dt"});
    return;
  }
  const std::string on = r.fastest_mode_states.empty() ? "" : " (" + join(r.fastest_mode_states) + ")";
  const std::string base = "fastest mode |λ| = " + num(r.fastest_mode) + " 1/s" + on + ", dt = " + num(r.dt) +
                           " s: dt·|λ| = " + num(r.dt_fastest);
  const std::string euler =
      "forward Euler differs from the exact ZOH by ‖A_euler − A_zoh‖/‖A_zoh‖ = " + num(100.0 * r.euler_zoh_difference) +
      " %";
  if (r.dt_fastest <= 0.5) {
    r.findings.push_back({Severity::info, "sampling", base + (r.discretization == "euler" ? "; " + euler : "")});
    return;
  }
  std::string why;
  if (r.discretization == "euler") {
    why =
        "forward Euler is inaccurate beyond dt·|λ| ~ 1 and unstable for an oscillatory mode at any dt (for a real "
        "decaying one beyond 2); " +
        euler + ". Use discretization: zoh or a shorter dt.";
  } else if (r.discretization == "tustin") {
    why =
        "Tustin keeps the mode stable but warps its frequency, and the sampled model may be too coarse to control "
        "it: the mode changes by e^" +
        num(r.dt_fastest) + " within one period. Shorten dt.";
  } else {
    why = std::string(r.discretization == "foh" ? "the hold" : "ZOH") +
          " is exact, but the sampled model may be too coarse to control the mode: it changes by a factor e^" +
          num(r.dt_fastest) + " = " + num(std::exp(r.dt_fastest)) + " between two control updates. Shorten dt (below " +
          num(0.5 / r.fastest_mode) + " s for dt·|λ| <= 0.5).";
  }
  r.findings.push_back({Severity::warning, "sampling", base + " > 0.5: " + why});
}

void closed_loop_findings(ModelReport& r) {
  const std::string head = "unconstrained closed loop at N = " + std::to_string(r.horizon) + ": spectral radius " +
                           num(r.unconstrained_radius);
  if (r.unconstrained_radius < 1.0) {
    r.findings.push_back({Severity::info, "closed_loop", head + " < 1 (stable while no constraint is active)"});
  } else {
    r.findings.push_back({Severity::warning, "closed_loop",
                          head + " >= 1: it diverges even with no constraint active. Raise the terminal weight QN or "
                                 "lengthen the horizon."});
  }
}

void steady_state_findings(ModelReport& r, const MpcProblem& p) {
  if (!r.steady_state_exists) return;  // check_steady_states said why
  for (const auto& b : r.out_of_bounds) {
    const std::string unit = unit_of(r, b.signal, b.input);
    std::string msg = "at t = " + num(b.first_time) + " s the reference's rest point needs " +
                      (b.input ? "input " : "state ") + b.signal + " = " + with_unit(b.first_value, unit) + ", " +
                      (b.above ? "above its bound " : "below its bound ") + with_unit(b.bound, unit) + " (" +
                      (b.input ? (b.above ? "input_max" : "input_min") : (b.above ? "state_max" : "state_min")) +
                      "); " + std::to_string(b.samples) + " of " + std::to_string(r.steady_state_samples) + " samples";
    if (b.worst_value != b.first_value)
      msg += ", furthest " + with_unit(b.worst_value, unit) + " at t = " + num(b.worst_time) + " s";
    r.findings.push_back({Severity::warning, "steady_state", msg});
  }
  for (const auto& m : r.misses) {
    const std::string unit = unit_of(r, m.state, false);
    if (m.held_samples > 0) {
      r.findings.push_back({Severity::warning, "steady_state",
                            "the reference is not a rest point where it holds still: at t = " + num(m.first_time) +
                                " s it asks " + m.state + " = " + with_unit(m.reference, unit) +
                                " but the closest steady state has " + with_unit(m.value, unit) + " (off by up to " +
                                with_unit(m.max_miss, unit) + " over " + std::to_string(m.samples) +
                                " samples); the MPC settles on a compromise weighted by Q"});
    } else {
      r.findings.push_back({Severity::info, "steady_state",
                            "the moving reference passes points that are not rest points (" + m.state +
                                " off by up to " + with_unit(m.max_miss, unit) + " from t = " + num(m.first_time) +
                                " s): tracked along the way, not held"});
    }
  }
  std::string range;
  for (int j = 0; j < r.nu; ++j) {
    const std::string& unit = r.input_units[static_cast<std::size_t>(j)];
    const bool bounded = std::isfinite(p.u_min(j)) || std::isfinite(p.u_max(j));
    range += (range.empty() ? "" : "; ") + r.input_names[static_cast<std::size_t>(j)] + " in " +
             interval(r.steady_input_min(j), r.steady_input_max(j), unit) +
             (bounded ? " (bounds " + interval(p.u_min(j), p.u_max(j), unit) + ")" : " (unbounded)");
  }
  if (r.out_of_bounds.empty())
    r.findings.push_back({Severity::info, "steady_state",
                          "every rest point of the reference (" + std::to_string(r.steady_state_samples) +
                              " samples) is within the bounds; steady-state inputs " + range});
}

}  // namespace

// -----------------------------------------------------------------------------------------
// [SECTION] Public
// -----------------------------------------------------------------------------------------

const char* to_string(Severity s) { return s == Severity::warning ? "warning" : "info"; }

int ModelReport::warnings() const {
  return static_cast<int>(std::count_if(findings.begin(), findings.end(),
                                        [](const ModelFinding& f) { return f.severity == Severity::warning; }));
}

int controllability_rank(const MatrixXd& A, const MatrixXd& B, double tol) {
  return static_cast<int>(reachable_basis(A, B, tol).cols());
}

ModelReport check_model(const Scenario& s) {
  const MpcProblem& p = s.problem;
  const LinearModel& md = p.model;
  ModelReport r;
  r.name = s.name;
  r.model = s.robot ? s.robot->name : s.model;
  r.kind = s.robot ? s.robot->kind : "builtin";
  r.nx = md.nx();
  r.nu = md.nu();
  r.horizon = p.horizon;
  r.dt = md.dt;
  r.has_continuous = s.continuous.A.size() > 0;
  r.discretization = r.has_continuous ? (s.robot ? s.robot->discretization : "zoh") : "discrete";
  r.state_names = s.robot ? s.robot->state_names : md.state_names;
  r.input_names = s.robot ? s.robot->input_names : md.input_names;
  r.state_units = s.robot ? s.robot->state_units : std::vector<std::string>{};
  r.input_units = s.robot ? s.robot->input_units : std::vector<std::string>{};
  r.state_units.resize(static_cast<std::size_t>(r.nx));
  r.input_units.resize(static_cast<std::size_t>(r.nu));

  // Modes: the sampled model's, paired with the continuous ones they come from.
  const Eigen::EigenSolver<MatrixXd> ed(md.A);
  r.discrete_eigenvalues = ed.eigenvalues();
  r.mode_states.assign(static_cast<std::size_t>(r.nx), {});
  if (r.has_continuous) {
    const Eigen::EigenSolver<MatrixXd> ec(s.continuous.A);
    std::vector<int> order(static_cast<std::size_t>(r.nx));
    for (int i = 0; i < r.nx; ++i) order[static_cast<std::size_t>(i)] = i;
    const Eigen::VectorXcd lc = ec.eigenvalues();
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return lc(a).real() != lc(b).real() ? lc(a).real() > lc(b).real() : lc(a).imag() > lc(b).imag();
    });
    r.continuous_eigenvalues.resize(r.nx);
    Eigen::VectorXcd paired(r.nx);
    std::vector<bool> used(static_cast<std::size_t>(r.nx), false);
    for (int k = 0; k < r.nx; ++k) {
      const int i = order[static_cast<std::size_t>(k)];
      r.continuous_eigenvalues(k) = lc(i);
      r.mode_states[static_cast<std::size_t>(k)] = dominant_states(ec.eigenvectors().col(i), r.state_names);
      const cplx target = sampled(lc(i), r.dt, r.discretization);
      int best = -1;
      for (int j = 0; j < r.nx; ++j)
        if (!used[static_cast<std::size_t>(j)] &&
            (best < 0 || std::abs(ed.eigenvalues()(j) - target) < std::abs(ed.eigenvalues()(best) - target)))
          best = j;
      used[static_cast<std::size_t>(best)] = true;
      paired(k) = ed.eigenvalues()(best);
    }
    r.discrete_eigenvalues = paired;
    const Eigen::Index fastest = [&] {
      Eigen::Index f = 0;
      r.continuous_eigenvalues.cwiseAbs().maxCoeff(&f);
      return f;
    }();
    r.fastest_mode = std::abs(r.continuous_eigenvalues(fastest));
    r.fastest_mode_states = r.mode_states[static_cast<std::size_t>(fastest)];
    r.dt_fastest = r.dt * r.fastest_mode;
    const MatrixXd Az = discretize_zoh(s.continuous, r.dt).A;
    const MatrixXd Ae = discretize_euler(s.continuous, r.dt).A;
    r.euler_zoh_difference = (Ae - Az).norm() / Az.norm();
  } else {
    std::vector<int> order(static_cast<std::size_t>(r.nx));
    for (int i = 0; i < r.nx; ++i) order[static_cast<std::size_t>(i)] = i;
    const Eigen::VectorXcd l = ed.eigenvalues();
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(l(a)) > std::abs(l(b)); });
    for (int k = 0; k < r.nx; ++k) {
      const int i = order[static_cast<std::size_t>(k)];
      r.discrete_eigenvalues(k) = l(i);
      r.mode_states[static_cast<std::size_t>(k)] = dominant_states(ed.eigenvectors().col(i), r.state_names);
    }
  }

  // Controllability of (A_d, B_d); observability with C selecting the measured states.
  const MatrixXd V = reachable_basis(md.A, md.B, 1e-9);
  r.controllability_rank = static_cast<int>(V.cols());
  r.uncontrollable = hidden_modes(md.A, complement(V), true, r.state_names);
  const bool estimator = s.estimator.kind != "none";
  const std::vector<int> measured = estimator ? measured_states(s.estimator, r.state_names, r.nx)
                                              : measured_states(EstimatorConfig{}, r.state_names, r.nx);
  MatrixXd C = MatrixXd::Zero(static_cast<Eigen::Index>(measured.size()), r.nx);
  for (std::size_t i = 0; i < measured.size(); ++i) {
    C(static_cast<Eigen::Index>(i), measured[i]) = 1.0;
    r.measured.push_back(r.state_names[static_cast<std::size_t>(measured[i])]);
  }
  const MatrixXd Vo = reachable_basis(md.A.transpose(), C.transpose(), 1e-9);
  r.observability_rank = static_cast<int>(Vo.cols());
  r.unobservable = hidden_modes(md.A, complement(Vo), false, r.state_names);

  r.unconstrained_radius = s.unconstrained_radius;

  mode_findings(r);
  rank_findings(r, estimator);
  sampling_findings(r);
  closed_loop_findings(r);
  check_steady_states(s, r);
  steady_state_findings(r, p);
  return r;
}

std::string model_report_text(const ModelReport& r) {
  std::ostringstream o;
  o << r.name << ": model " << r.model << " (" << r.kind << ", "
    << (r.has_continuous ? r.discretization + " at dt = " + num(r.dt) + " s"
                         : "discrete-time, dt = " + num(r.dt) + " s")
    << "), N = " << r.horizon << ", " << r.nx << " state" << (r.nx == 1 ? "" : "s") << ", " << r.nu << " input"
    << (r.nu == 1 ? "" : "s") << "\n\n";
  o << "modes\n  " << (r.has_continuous ? pad("continuous λ [1/s]", 22) : "") << pad("sampled λ_d", 22)
    << pad("|λ_d|", 10) << pad("", 10) << "on\n";
  for (int k = 0; k < r.nx; ++k) {
    const cplx d = r.discrete_eigenvalues(k);
    const double a = std::abs(d);
    const char* tag = a > 1.0 + 1e-9 ? "unstable" : a >= 1.0 - 1e-9 ? "marginal" : "";
    o << "  " << (r.has_continuous ? pad(complex_text(r.continuous_eigenvalues(k)), 22) : "")
      << pad(complex_text(d), 22) << pad(num(a), 10) << pad(tag, 10) << join(r.mode_states[static_cast<std::size_t>(k)])
      << "\n";
  }
  o << "controllability rank of (A_d, B_d): " << r.controllability_rank << " of " << r.nx << "\n";
  o << "observability rank of (A_d, C), measured " << join(r.measured) << ": " << r.observability_rank << " of " << r.nx
    << "\n";
  if (r.has_continuous) {
    o << "fastest mode: |λ| = " << num(r.fastest_mode) << " 1/s";
    if (r.fastest_mode > 0 && !r.fastest_mode_states.empty()) o << " (" << join(r.fastest_mode_states) << ")";
    o << ", dt·|λ| = " << num(r.dt_fastest)
      << "; Euler vs ZOH ‖A_euler − A_zoh‖/‖A_zoh‖ = " << num(100.0 * r.euler_zoh_difference) << " %\n";
  }
  o << "unconstrained closed-loop spectral radius at N = " << r.horizon << ": " << num(r.unconstrained_radius) << "\n";
  o << "steady states: " << r.steady_state_samples << " reference samples, tracked " << join(r.tracked);
  if (!r.steady_state_exists) {
    o << ": none exists\n";
  } else {
    for (int j = 0; j < r.nu; ++j)
      o << (j == 0 ? "; inputs " : ", ") << r.input_names[static_cast<std::size_t>(j)] << " in "
        << interval(r.steady_input_min(j), r.steady_input_max(j), r.input_units[static_cast<std::size_t>(j)]);
    o << "\n";
  }
  o << "\nfindings (" << r.warnings() << " warning" << (r.warnings() == 1 ? "" : "s") << "):\n";
  for (const auto& f : r.findings) o << "  " << to_string(f.severity) << " [" << f.topic << "] " << f.message << "\n";
  return o.str();
}

std::string model_report_json(const ModelReport& r) {
  using json = nlohmann::ordered_json;
  const auto cplx_list = [](const Eigen::VectorXcd& v) {
    json a = json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back({v(i).real(), v(i).imag()});
    return a;
  };
  const auto signals = [](const std::vector<std::string>& names, const std::vector<std::string>& units) {
    json a = json::array();
    for (std::size_t i = 0; i < names.size(); ++i) a.push_back({{"name", names[i]}, {"unit", units[i]}});
    return a;
  };
  const auto hidden = [](const std::vector<HiddenMode>& modes) {
    json a = json::array();
    for (const auto& m : modes)
      a.push_back(
          {{"eigenvalue", {m.eigenvalue.real(), m.eigenvalue.imag()}}, {"stable", m.stable}, {"states", m.states}});
    return a;
  };
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["name"] = r.name;
  j["model"] = r.model;
  j["kind"] = r.kind;
  j["discretization"] = r.discretization;
  j["nx"] = r.nx;
  j["nu"] = r.nu;
  j["dt"] = r.dt;
  j["horizon"] = r.horizon;
  j["states"] = signals(r.state_names, r.state_units);
  j["inputs"] = signals(r.input_names, r.input_units);
  j["continuous_eigenvalues"] = r.has_continuous ? cplx_list(r.continuous_eigenvalues) : json(nullptr);
  j["discrete_eigenvalues"] = cplx_list(r.discrete_eigenvalues);
  j["mode_states"] = r.mode_states;
  j["controllability_rank"] = r.controllability_rank;
  j["uncontrollable_modes"] = hidden(r.uncontrollable);
  j["measured"] = r.measured;
  j["observability_rank"] = r.observability_rank;
  j["unobservable_modes"] = hidden(r.unobservable);
  j["fastest_mode"] = r.has_continuous ? json(r.fastest_mode) : json(nullptr);
  j["fastest_mode_states"] = r.fastest_mode_states;
  j["dt_fastest_mode"] = r.has_continuous ? json(r.dt_fastest) : json(nullptr);
  j["euler_vs_zoh"] = finite_or_null(r.euler_zoh_difference);
  j["unconstrained_spectral_radius"] = finite_or_null(r.unconstrained_radius);
  json ss;
  ss["samples"] = r.steady_state_samples;
  ss["exists"] = r.steady_state_exists;
  ss["tracked"] = r.tracked;
  ss["out_of_bounds"] = json::array();
  for (const auto& b : r.out_of_bounds)
    ss["out_of_bounds"].push_back({{"signal", b.signal},
                                   {"kind", b.input ? "input" : "state"},
                                   {"side", b.above ? "max" : "min"},
                                   {"bound", b.bound},
                                   {"first_time", b.first_time},
                                   {"first_value", b.first_value},
                                   {"worst_time", b.worst_time},
                                   {"worst_value", b.worst_value},
                                   {"samples", b.samples}});
  ss["misses"] = json::array();
  for (const auto& m : r.misses)
    ss["misses"].push_back({{"state", m.state},
                            {"first_time", m.first_time},
                            {"reference", m.reference},
                            {"value", m.value},
                            {"max_miss", m.max_miss},
                            {"samples", m.samples},
                            {"held_samples", m.held_samples}});
  if (r.steady_state_exists) {
    json range = json::object();
    for (int i = 0; i < r.nu; ++i)
      range[r.input_names[static_cast<std::size_t>(i)]] = {r.steady_input_min(i), r.steady_input_max(i)};
    ss["input_range"] = range;
  }
  j["steady_state"] = ss;
  j["warnings"] = r.warnings();
  j["findings"] = json::array();
  for (const auto& f : r.findings)
    j["findings"].push_back({{"severity", to_string(f.severity)}, {"topic", f.topic}, {"message", f.message}});
  return j.dump(2);
}

}  // namespace mpc
