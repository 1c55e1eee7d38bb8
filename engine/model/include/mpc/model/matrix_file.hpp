#pragma once
// Model matrices from files: Matrix Market (.mtx) and CSV (.csv) files of one matrix, and the
// numeric variables of MATLAB/Octave .mat files (read and written through matio).
//
// Errors are InputError(where, ...) with `where` the caller's key ("model.A"); the message names
// the file, and the line where there is one, and says what to fix:
//   model.A: A.csv:3: column 2: 'nan' is not a finite number
#include <Eigen/Dense>
#include <map>
#include <string>

namespace mpc {

/// Dense matrices from files are refused beyond this many entries (a size line declaring more
/// is an error before anything is allocated).
inline constexpr long long kMaxMatrixFileEntries = 100'000'000;

/// One matrix from a file, by extension (case-insensitive):
/// - `.mtx`: Matrix Market, `array` or `coordinate`, `real` or `integer`, `general` or
///   `symmetric` (a symmetric coordinate file may store either triangle); see
///   mpc/common/matrix_market.hpp. At most kMaxMatrixFileEntries rows x columns.
/// - `.csv`: one row per line, numbers separated by commas, every row the same length; blank
///   lines and `#` comment lines skipped; see parse_matrix_csv in mpc/common/csv.hpp.
/// Every value must be finite. Throws InputError(where, "<path>[:<line>]: ...") for a missing or
/// unreadable file, another extension, or anything the format does not allow.
Eigen::MatrixXd read_matrix_file(const std::string& path, const std::string& where);

/// The numeric content of a .mat file.
struct MatFileContents {
  /// Every numeric 2-D variable that is neither sparse, complex nor logical, by name, as doubles
  /// (single and integer classes converted; a scalar such as Ts is 1x1; [] is 0x0).
  std::map<std::string, Eigen::MatrixXd> matrices;
  /// The other variables, by name, with what they are ("char 1x5", "sparse 2x2", "complex
  /// double 1x2", "struct 1x1", "logical 1x1", "3-D double", ...), for messages.
  std::map<std::string, std::string> skipped;
  /// The matrix `name`, or InputError(where, "<path> has no numeric matrix 'name' (it has A, B, C;
  /// skipped: label (char 1x5))") naming what the file has.
  const Eigen::MatrixXd& get(const std::string& name, const std::string& path, const std::string& where) const;
};

/// Reads a MATLAB/Octave .mat file: v4, v5 (Octave's -v6), v7 (compressed) or v7.3 (HDF5, as
/// MATLAB writes it; Octave's own -hdf5 layout is not a .mat file). Throws InputError(where,
/// "<path>: ...") when the file is missing or unreadable, not a .mat file, or a variable cannot
/// be read. Matio's own diagnostics are captured into these messages, never printed.
MatFileContents load_mat_file(const std::string& path, const std::string& where);
/// load_mat_file(path, where).matrices.
std::map<std::string, Eigen::MatrixXd> read_mat_file(const std::string& path, const std::string& where);

enum class MatFileVersion { v5, v73 };

/// Writes `vars` as double matrices into a .mat file (v5 by default; v7.3 is HDF5), atomically:
/// the file is built in a temporary file, then written with write_file_atomic (a reader sees the
/// old file or the whole new one). Names must be MATLAB variable names (a letter, then letters,
/// digits or '_', at most 63 characters). Throws InputError(path, ...) on a bad name or when the
/// file cannot be written.
void write_mat_file(const std::string& path, const std::map<std::string, Eigen::MatrixXd>& vars,
                    MatFileVersion version = MatFileVersion::v5);

}  // namespace mpc
