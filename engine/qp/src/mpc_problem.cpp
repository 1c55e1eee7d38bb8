#include "mpc/qp/mpc_problem.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "mpc/common/error.hpp"
#include "mpc/linalg/riccati_equations.hpp"

namespace mpc {
namespace {

std::string size_str(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + "x" + std::to_string(c); }

void check_weight(const Eigen::MatrixXd& W, int n, const std::string& where) {
  if (W.rows() != n || W.cols() != n)
    throw InputError(where, "expected " + size_str(n, n) + ", got " + size_str(W.rows(), W.cols()));
  if (!W.allFinite()) throw InputError(where, "weights must be finite");
  if ((W - W.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + W.cwiseAbs().maxCoeff()))
    throw InputError(where, "must be symmetric");
  double min_eig = 0.0;
  if (!weight_positive_semidefinite(W, &min_eig))
    throw InputError(where, "must be positive semidefinite (smallest eigenvalue " + std::to_string(min_eig) +
                                "); weights must be >= 0");
}

void check_bounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int n, const std::string& lo_key,
                  const std::string& hi_key) {
  if (lo.size() != n)
    throw InputError(lo_key, "expected " + std::to_string(n) + " entries, got " + std::to_string(lo.size()));
  if (hi.size() != n)
    throw InputError(hi_key, "expected " + std::to_string(n) + " entries, got " + std::to_string(hi.size()));
  for (int i = 0; i < n; ++i) {
    if (std::isnan(lo(i))) throw InputError(lo_key + "[" + std::to_string(i) + "]", "is NaN; use -.inf for no bound");
    if (std::isnan(hi(i))) throw InputError(hi_key + "[" + std::to_string(i) + "]", "is NaN; use .inf for no bound");
    if (lo(i) > hi(i))
      throw InputError(lo_key + "[" + std::to_string(i) + "]",
                       "minimum " + std::to_string(lo(i)) + " exceeds maximum " + std::to_string(hi(i)));
  }
}

}  // namespace

void MpcProblem::validate() const {
  model.validate();
  if (horizon < 1) throw InputError("controller.horizon", "must be >= 1, got " + std::to_string(horizon));
  check_weight(Q, nx(), "controller.Q");
  check_weight(QN, nx(), "controller.QN");
  check_weight(R, nu(), "controller.R");
  check_bounds(x_min, x_max, nx(), "controller.bounds.state_min", "controller.bounds.state_max");
  check_bounds(u_min, u_max, nu(), "controller.bounds.input_min", "controller.bounds.input_max");
}

bool weight_positive_semidefinite(const Eigen::MatrixXd& W, double* min_eig) {
  if (W.size() == 0) return true;
  const double lmin =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(W, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
  if (min_eig) *min_eig = lmin;
  return lmin >= -1e-9 * (1.0 + W.cwiseAbs().maxCoeff());
}

double unconstrained_spectral_radius(const MpcProblem& p) {
  // The receding-horizon law applies the first-stage gain K_0 of the finite-horizon LQR, so
  // the unconstrained loop is x+ = (A − B K_0) x.
  const Eigen::MatrixXd& A = p.model.A;
  const Eigen::MatrixXd& B = p.model.B;
  const Eigen::MatrixXd K = finite_horizon_lqr_gain(A, B, p.Q, p.R, p.QN, p.horizon);
  const Eigen::MatrixXd Acl = A - B * K;
  return Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace mpc
