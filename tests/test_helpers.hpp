#pragma once
// Shared test utilities.
#include <Eigen/Dense>
#include <random>
#include <string>

#include "mpc/qp/qp.hpp"

namespace mpc::test {

inline std::string source_path(const std::string& rel) { return std::string(MPC_SOURCE_DIR) + "/" + rel; }

/// The Maros–Meszaros problems the tests solve, copied from the full set with their rows of
/// optima.csv and osqp_baseline.csv (tests/data/maros_meszaros/README.md).
inline std::string maros_meszaros_dir() { return source_path("tests/data/maros_meszaros"); }

/// Random convex QP: P = MᵀM + δI (upper triangle, sparse with density), A random sparse,
/// bounds around A x_feasible so the problem is feasible. Some rows are equalities.
Qp random_qp(int n, int m, unsigned seed, double density = 0.3, double equality_fraction = 0.0);

}  // namespace mpc::test
