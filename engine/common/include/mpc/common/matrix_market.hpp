#pragma once
// Matrix Market files (the one parser: model matrices and QP sequence folders both read through
// it). Supported: `%%MatrixMarket matrix coordinate|array real|integer|double general|symmetric`.
// A symmetric coordinate file may store either triangle (or a mix, without duplicates); a
// symmetric array file stores the lower triangle column by column, as the format says. Comment
// lines (`%`) and blank lines may stand anywhere after the header.
//
// Every error is an InputError whose where() is "<file>:<line>" and whose message says what is
// wrong and what was expected ("expected 3 numbers, got 2", "row index 3 out of range 1..2").
#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

namespace mpc {

/// One value of a coordinate file: 0-based row and column, the value and its line.
struct MatrixMarketEntry {
  int row = 0, col = 0;
  double value = 0.0;
  int line = 0;
};

/// A Matrix Market file as stored, before it becomes a sparse or a dense matrix.
struct MatrixMarketFile {
  bool coordinate = true;                  ///< false for `array`
  bool symmetric = false;                  ///< `symmetric` symmetry
  long long rows = 0, cols = 0;            ///< from the size line
  int size_line = 0;                       ///< the size line's line number
  std::vector<MatrixMarketEntry> entries;  ///< coordinate: as stored (symmetric: the triangle(s) as found)
  Eigen::MatrixXd dense;                   ///< array: rows x cols (symmetric: both triangles filled)
};

struct MatrixMarketOptions {
  /// Array values may be ±inf (bounds); coordinate values must always be finite. NaN is always
  /// an error.
  bool allow_infinite = false;
  /// Refuse a size line declaring more than this many rows x columns (0: no limit), before
  /// anything is allocated: for readers that make a dense matrix of a coordinate file.
  long long max_dense_entries = 0;
};

/// Parses Matrix Market text (`path` names the source in errors): the header, the size line,
/// then exactly the declared number of value lines; indices in range, values finite (see
/// options). Memory is allocated for at most as many values as the text has lines, so a size
/// line declaring more entries than the file holds fails with "unexpected end of file" without
/// allocating for them.
MatrixMarketFile parse_matrix_market_text(const std::string& text, const std::string& path,
                                          const MatrixMarketOptions& options = {});
/// The same, from a file (InputError(path, "cannot open: ...") if it cannot be read).
MatrixMarketFile load_matrix_market(const std::string& path, const MatrixMarketOptions& options = {});

/// Sorts coordinate entries by column, then row, and throws InputError("<path>:<line>",
/// "duplicate entry (i, j), also on line L") if two name the same position (1-based; for a
/// `symmetric` file the message adds that it stores one triangle).
void sort_matrix_market_entries(std::vector<MatrixMarketEntry>& entries, const std::string& path,
                                bool symmetric = false);

/// The file as a dense matrix: array files as read; coordinate files with zeros elsewhere, a
/// symmetric one mirrored (each off-diagonal entry placed at (i, j) and (j, i); storing both is
/// a duplicate). Duplicates are errors as in sort_matrix_market_entries.
Eigen::MatrixXd matrix_market_dense(MatrixMarketFile file, const std::string& path);

/// (rows, cols) from a Matrix Market file's size line, reading only up to it.
std::pair<long long, long long> read_matrix_market_size(const std::string& path);

}  // namespace mpc
