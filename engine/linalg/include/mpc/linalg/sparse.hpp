#pragma once
// The sparse matrix type of the engine: compressed sparse columns, int indices.
#include <Eigen/SparseCore>

namespace mpc {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

}  // namespace mpc
