#pragma once
// QP sequences on disk (DESIGN.md §5, "QP sequence"): a folder with
//   P.mtx  n x n, Matrix Market coordinate real, `symmetric` (either triangle) or `general` (both)
//   A.mtx  m x n, Matrix Market coordinate real general
//   q.mtx  n x K, l.mtx, u.mtx  m x K: Matrix Market array real general, one column per step
//   README.txt (optional) variable and row order;  meta.txt (optional) `key = value`, `r` the
//   objective constant.
// Each step k is the QP  minimize ½ xᵀPx + q_kᵀx + r  subject to  l_k ≤ A x ≤ u_k.
// Values with |v| ≥ kInfinity (1e20) in l and u are infinite and read as ±1e30.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "mpc/common/matrix_market.hpp"
#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

/// The magnitude infinite bounds are stored with (QpBuilder and the Maros–Meszaros files use it).
inline constexpr double kInfiniteBound = 1e30;

/// A Matrix Market file's content (parsed by mpc/common/matrix_market.hpp). Coordinate files are
/// returned as a compressed CSC matrix (symmetric files with the stored triangle only, as
/// found); array files as a dense matrix (symmetric ones with both triangles).
struct MatrixMarket {
  bool coordinate = true;  ///< false for `array`
  bool symmetric = false;  ///< `symmetric` symmetry
  SparseMatrix sparse;     ///< coordinate: rows x cols, the entries as stored
  Eigen::MatrixXd dense;   ///< array: rows x cols
};

/// Reads `coordinate|array real|integer general|symmetric`.
/// Throws InputError("<path>:<line>", ...) for a wrong header, a malformed or truncated line,
/// NaN or ±inf in a coordinate entry, NaN in an array entry, an index out of range, a duplicate
/// entry or too many/few entries.
MatrixMarket read_matrix_market(const std::string& path);
/// The same, from text already in memory (`path` only names the source in errors).
MatrixMarket parse_matrix_market(const std::string& text, const std::string& path);
// read_matrix_market_size(path): in mpc/common/matrix_market.hpp.

/// P as its upper triangle (CSC, compressed) from a Matrix Market P file; an entry of magnitude
/// ≥ kInfinity is an InputError("<path>:<line>") (a coefficient must be finite). `symmetric`: every
/// entry (i, j) is placed at (min, max), so either triangle (or a mix, without duplicates) is
/// accepted. `general`: both triangles must agree, |P_ij − P_ji| ≤ 1e-10·max(|P_ij|, |P_ji|),
/// else InputError("<path>", "not symmetric: P(i, j) = a but P(j, i) = b") (1-based indices).
SparseMatrix read_symmetric_upper(const std::string& path);

/// Coordinate file text, 17 significant digits (round-trips every double). `symmetric` writes
/// M (given as its upper triangle; an entry below the diagonal is an InputError("qp.P")) as the
/// lower triangle under a `symmetric` header.
std::string format_matrix_market(const SparseMatrix& M, bool symmetric, const std::string& comment = {});
/// Array file text, column-major, 17 significant digits.
std::string format_matrix_market(const Eigen::MatrixXd& M, const std::string& comment = {});

struct QpSequence {
  Qp first;                         ///< P (upper), A, and the step-0 vectors q, l, u
  Eigen::MatrixXd q;                ///< n x steps
  Eigen::MatrixXd l;                ///< m x steps, ±1e30 for infinite
  Eigen::MatrixXd u;                ///< m x steps, ±1e30 for infinite
  double objective_constant = 0.0;  ///< r, added to ½xᵀPx + qᵀx to give the problem's objective
  std::string name;                 ///< folder name when loaded, or what the recorder names it
  std::string readme;               ///< README.txt content (variable and row order), may be empty
  int steps() const { return static_cast<int>(q.cols()); }
  int n() const { return first.n(); }
  int m() const { return first.m(); }
  /// Sets first.q/l/u to step k's columns (0 ≤ k < steps()).
  void select_step(int k);
};

/// Reads a QP sequence folder. q, l, u must have the same number of columns, or one column
/// (repeated for every step). Bounds with |v| ≥ kInfinity become ±kInfiniteBound. Checks the
/// sizes against each other (A's columns, q's rows against P; l's and u's rows against A, on
/// their size lines, before any value is made dense; at most 10^8 values in q, l or u) and
/// against meta.txt's n and m when present; and for every step the values Qp::validate
/// requires (q and the entries of P and A below kInfinity in magnitude, no +infinite lower or
/// −infinite upper bound, l ≤ u), each message with the value as the file gives it. Duplicate
/// coordinate entries are refused, not summed. Throws InputError naming the file and the line
/// (or column and row) and, for sizes, both sizes.
QpSequence load_qp_sequence(const std::string& dir);

/// Writes P.mtx (symmetric, lower triangle), A.mtx, q.mtx, l.mtx, u.mtx, meta.txt (name, n, m,
/// steps, r) and README.txt (if seq.readme is not empty) into `dir`, creating it. Every file is
/// written atomically. Infinite bounds are written as ±1e30.
void write_qp_sequence(const std::string& dir, const QpSequence& seq);

/// README.txt text for an MPC QP: the variable order x = [q_0..q_N, u_0..u_{N-1}] and the row
/// groups, with 0-based index ranges.
std::string describe_mpc_layout(const SparseLayout& layout, const std::vector<std::string>& state_names,
                                const std::vector<std::string>& input_names);

}  // namespace mpc
