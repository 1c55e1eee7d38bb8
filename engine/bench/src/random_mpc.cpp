// Random constrained MPC problems (the OSQP benchmark suite's control class) and closed-loop
// QP sequences on them.
#include "mpc/bench/random_mpc.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>

#include "mpc/bench/estimation_bench.hpp"
#include "mpc/common/error.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/active_set.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here "x" + std::to_string(i).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace mpc {
namespace {

/// Column-major fill from the generator, so the draw order is fixed.
Eigen::MatrixXd standard_normal(GaussianRng& rng, int rows, int cols) {
  Eigen::MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = rng.normal();
  return M;
}

double spectral_radius(const Eigen::MatrixXd& A) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

/// A with every eigenvalue |λ| > rho moved to rho λ / |λ|: A' = Re(V Λ' V⁻¹). Conjugate pairs
/// move together, so A' is real up to rounding. If the eigenvector basis is too ill-conditioned
/// for the reconstruction to keep ρ(A') ≤ rho, A' = A rho / ρ(A) instead.
Eigen::MatrixXd shrink_spectrum(const Eigen::MatrixXd& A, double rho) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A, true);
  if (es.info() == Eigen::Success) {
    Eigen::VectorXcd lambda = es.eigenvalues();
    for (Eigen::Index i = 0; i < lambda.size(); ++i) {
      const double a = std::abs(lambda(i));
      if (a > rho) lambda(i) *= rho / a;
    }
    const Eigen::MatrixXcd& V = es.eigenvectors();
    const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
    const Eigen::MatrixXcd M = V * lambda.asDiagonal() * lu.inverse();
    const Eigen::MatrixXd out = M.real();
    if (out.allFinite() && spectral_radius(out) <= rho * (1.0 + 1e-9)) return out;
  }
  const double r = spectral_radius(A);
  return r > rho ? Eigen::MatrixXd(A * (rho / r)) : A;
}

/// Some state bound of q_1..q_N or input bound of u_0..u_{N-1} is met with equality:
/// |x_i − bound| ≤ 1e-7 (1 + |bound|).
bool has_active_box(const MpcProblem& p, const SparseLayout& lay, const Eigen::VectorXd& x) {
  auto at = [](double v, double lo, double hi) {
    return std::abs(v - lo) <= 1e-7 * (1.0 + std::abs(lo)) || std::abs(v - hi) <= 1e-7 * (1.0 + std::abs(hi));
  };
  for (int k = 1; k <= lay.N; ++k)
    for (int i = 0; i < lay.nx; ++i)
      if (at(x(lay.state(k) + i), p.x_min(i), p.x_max(i))) return true;
  for (int k = 0; k < lay.N; ++k)
    for (int j = 0; j < lay.nu; ++j)
      if (at(x(lay.input(k) + j), p.u_min(j), p.u_max(j))) return true;
  return false;
}

}  // namespace

std::string random_mpc_name(int nx, int nu, int N, std::uint64_t seed) {
  return "random_mpc_nx" + std::to_string(nx) + "_nu" + std::to_string(nu) + "_N" + std::to_string(N) + "_seed" +
         std::to_string(seed);
}

MpcProblem random_mpc_problem(int nx, int nu, int N, std::uint64_t seed) {
  if (nx < 1 || nu < 1 || N < 1)
    throw InputError("random_mpc", "need nx, nu, N >= 1, got " + std::to_string(nx) + ", " + std::to_string(nu) + ", " +
                                       std::to_string(N));
  GaussianRng rng(seed);
  MpcProblem p;
  p.horizon = N;
  LinearModel& m = p.model;
  m.A =
      shrink_spectrum(Eigen::MatrixXd::Identity(nx, nx) + 0.1 * standard_normal(rng, nx, nx), kRandomMpcSpectralRadius);
  m.B = standard_normal(rng, nx, nu);
  m.c = Eigen::VectorXd::Zero(nx);
  m.dt = 1.0;
  for (int i = 0; i < nx; ++i) m.state_names.push_back("x" + std::to_string(i));
  for (int j = 0; j < nu; ++j) m.input_names.push_back("u" + std::to_string(j));

  // Q: about 70 % of the diagonal random in (0, 1], the rest zero; never all zero.
  Eigen::VectorXd d(nx);
  for (int i = 0; i < nx; ++i) {
    const bool on = rng.uniform() <= 0.7;
    const double v = rng.uniform();
    d(i) = on ? v : 0.0;
  }
  if (d.maxCoeff() == 0.0) d(0) = rng.uniform();
  p.Q = d.asDiagonal();
  p.R = 0.1 * Eigen::MatrixXd::Identity(nu, nu);
  const LqrSolution lqr = solve_lqr(m.A, m.B, p.Q, p.R);
  if (!lqr.converged || !lqr.X.allFinite())
    throw InputError("random_mpc",
                     "the Riccati equation for QN did not converge (" + random_mpc_name(nx, nu, N, seed) + ")");
  p.QN = lqr.X;

  p.x_max.resize(nx);
  for (int i = 0; i < nx; ++i) p.x_max(i) = 1.0 + rng.uniform();
  p.x_min = -p.x_max;
  Eigen::VectorXd xs(nx);
  for (int i = 0; i < nx; ++i) xs(i) = (rng.uniform() - 0.5) * p.x_max(i);
  const Eigen::VectorXd u_lqr = (lqr.K * xs).cwiseAbs();
  const double floor = 1e-3 * std::max(u_lqr.maxCoeff(), 1e-3);
  p.u_max.resize(nu);
  for (int j = 0; j < nu; ++j) p.u_max(j) = std::max((0.2 + 0.3 * rng.uniform()) * u_lqr(j), floor);
  p.u_min = -p.u_max;
  p.validate();
  return p;
}

QpSequence random_mpc_sequence(const MpcProblem& problem, int steps, std::uint64_t seed, RandomMpcSequenceInfo* info) {
  if (steps < 1) throw InputError("random_mpc", "steps must be >= 1, got " + std::to_string(steps));
  problem.validate();
  const int nx = problem.nx(), nu = problem.nu(), N = problem.horizon;
  GaussianRng rng(seed);
  QpBuilder builder(problem);
  const SparseLayout& lay = builder.layout();
  const Eigen::MatrixXd x_ref = Eigen::MatrixXd::Zero(nx, N + 1);
  const Eigen::MatrixXd u_ref = Eigen::MatrixXd::Zero(nu, N);

  QpSequence seq;
  seq.first = builder.qp();
  seq.q.resize(lay.n(), steps);
  seq.l.resize(lay.m(), steps);
  seq.u.resize(lay.m(), steps);
  seq.name = random_mpc_name(nx, nu, N, seed);
  seq.readme = describe_mpc_layout(lay, problem.model.state_names, problem.model.input_names);
  if (info) {
    info->x_hat.resize(nx, steps);
    info->kicks = 0;
  }

  ActiveSetSettings exact;
  exact.hot_start = false;  // every step on its own: the result does not depend on the path
  const std::unique_ptr<QpSolver> solver = make_active_set_solver(problem, exact);
  if (solver->setup(builder.qp()) != SolveStatus::unsolved)
    throw InputError("random_mpc", "the exact solver refused the problem's QP");

  enum class Outcome { active, inactive, infeasible };
  auto solve_at = [&](const Eigen::VectorXd& x0) {
    builder.update(x0, x_ref, u_ref);
    solver->update_q(builder.q());
    solver->update_bounds(builder.l(), builder.u());
    const QpResult& r = solver->solve();
    if (!is_success(r.status)) return Outcome::infeasible;
    return has_active_box(problem, lay, r.x) ? Outcome::active : Outcome::inactive;
  };

  Eigen::VectorXd x(nx), w(nx);
  for (int i = 0; i < nx; ++i) x(i) = (rng.uniform() - 0.5) * problem.x_max(i);
  for (int k = 0; k < steps; ++k) {
    Outcome o = solve_at(x);
    if (o != Outcome::active) {
      if (info) ++info->kicks;
      if (x.norm() == 0.0)
        for (int i = 0; i < nx; ++i) x(i) = (rng.uniform() - 0.5) * problem.x_max(i);
      // Scale factors: lo has no active box, hi is infeasible (0 when not yet known).
      double lo = o == Outcome::inactive ? 1.0 : 0.0, hi = o == Outcome::infeasible ? 1.0 : 0.0;
      const Eigen::VectorXd x_base = x;
      for (int it = 0; it < 60 && o != Outcome::active; ++it) {
        const double s = hi == 0.0 ? 2.0 * lo : 0.5 * (lo + hi);
        o = solve_at(s * x_base);
        if (o == Outcome::inactive) lo = s;
        if (o == Outcome::infeasible) hi = s;
        x = s * x_base;
      }
      if (o == Outcome::infeasible) {  // give up on activity, keep a feasible state
        x = lo * x_base;
        solve_at(x);
      }
    }
    seq.q.col(k) = builder.q();
    seq.l.col(k) = builder.l();
    seq.u.col(k) = builder.u();
    if (info) info->x_hat.col(k) = x;
    const Eigen::VectorXd& z = solver->result().x;
    for (int i = 0; i < nx; ++i) w(i) = 0.2 * problem.x_max(i) * rng.normal();
    x = problem.model.A * x + problem.model.B * z.segment(lay.input(0), nu) + w;
  }
  seq.select_step(0);
  return seq;
}

}  // namespace mpc
