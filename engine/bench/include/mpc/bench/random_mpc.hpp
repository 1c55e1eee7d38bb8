#pragma once
// Random constrained MPC problems, the control class of the OSQP benchmark suite (Stellato et
// al., "OSQP: an operator splitting solver for quadratic programs", 2020, §7.1 "Control"),
// and closed-loop QP sequences on them for the solver benchmarks.
//
// The class, for a seed:
//   A  = I + 0.1 G_A (G_A: nx x nx standard normal), then every eigenvalue λ with |λ| > ρ_max is
//        moved radially onto |λ| = ρ_max (A = Re(V Λ' V⁻¹)), so ρ(A) ≤ ρ_max = 0.99;
//   B  = G_B (nx x nu standard normal);
//   Q  = diag(d), d_i ~ U(0, 1) with probability 0.7, else 0 (at least one d_i > 0);
//   R  = 0.1 I;  QN = X, the stabilizing solution of the control DARE
//        X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q, so the tail cost is the infinite-horizon cost;
//   |q_k,i| ≤ 1 + U(0, 1) (k ≥ 1);
//   |u_k,j| ≤ (0.2 + 0.3 U(0, 1)) |(K x_s)_j|, with K = (R + BᵀXB)⁻¹ BᵀXA the LQR gain and x_s
//        a random state in the half box (|x_s,i| ≤ ½ x_max,i): the inputs get 20–50 % of what the
//        unconstrained LQR uses from a typical state, so the input boxes bind in closed loop.
#include <cstdint>
#include <string>

#include "mpc/control/controller.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/qp/mpc_problem.hpp"

namespace mpc {

/// Largest eigenvalue magnitude of a random_mpc_problem's A.
inline constexpr double kRandomMpcSpectralRadius = 0.99;

/// The random MPC class above (nx ≥ 1, nu ≥ 1, N ≥ 1), deterministic for a seed on every
/// platform (GaussianRng: mt19937_64 and Box–Muller). dt = 1 (discrete-time by construction),
/// c = 0, names x0.., u0... Throws InputError("random_mpc") for bad sizes or if the DARE does
/// not converge.
MpcProblem random_mpc_problem(int nx, int nu, int N, std::uint64_t seed);

struct RandomMpcSequenceInfo {
  Eigen::MatrixXd x_hat;  ///< nx x steps, the state each step's QP starts from
  int kicks = 0;          ///< steps whose state was rescaled to make a box active (see below)
};

/// A closed-loop QP sequence on `problem` (zero reference, regulation to the origin), as the
/// MPC would see it: x̂_0 uniform in the half state box; each step the QpBuilder QP for x̂_k is
/// solved exactly (active-set solver), u_0 is applied and
///   x̂_{k+1} = A x̂_k + B u_0 + w_k,  w_k,i = 0.2 x_max,i g  (g standard normal),
/// a disturbance about as large as the input boxes can reject, so the loop stays near its
/// limits. A step whose exact solution touches no box (|x_i − bound| ≤ 1e-7 (1 + |bound|)) is
/// rescaled before it is recorded, x̂_k ← s x̂_k with s > 1 found by doubling and bisection
/// between "no box active" and "infeasible" (the feasible x̂ form a convex set containing 0),
/// and counted in info->kicks; a step that is infeasible is pulled back the same way. So every
/// recorded step has an active box. P and A are QpBuilder's; q, l, u one column per step;
/// readme describes the layout. Deterministic for (problem, steps, seed).
/// Throws InputError("random_mpc") if steps < 1.
QpSequence random_mpc_sequence(const MpcProblem& problem, int steps, std::uint64_t seed,
                               RandomMpcSequenceInfo* info = nullptr);

/// "random_mpc_nx<nx>_nu<nu>_N<N>_seed<seed>".
std::string random_mpc_name(int nx, int nu, int N, std::uint64_t seed);

}  // namespace mpc
