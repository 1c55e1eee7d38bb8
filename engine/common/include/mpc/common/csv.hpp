#pragma once
// CSV tables with a time column (robot logs and CSV references), and CSV matrices.
//
// Format: a header row of column names, time [s] first; then one sample per line, fields
// separated by commas (spaces around a field are ignored, CRLF accepted, blank lines at the
// end ignored). Values are parsed strictly: the whole field must be a number. In data columns
// an empty field or nan/NaN is a missing value, kept as NaN (a bad sample: the estimator's
// gate drops it and counts it); any other text is an error. Time must be finite and strictly
// increasing. A last line that ends without a newline and has fewer fields than the header
// (a log cut off while writing) is dropped: Log::truncated_last_line is set and a warning is
// logged. Every error is an InputError whose where() is "<file>:<line>" and whose message
// names the column ("column 3 'az': not a number: 'x1'").
#include <Eigen/Dense>
#include <string>
#include <string_view>
#include <vector>

namespace mpc {

struct Log {
  std::string source;                ///< file name used in messages
  std::string time_column;           ///< name of the first column
  std::vector<std::string> columns;  ///< data column names (the time column excluded)
  Eigen::VectorXd t;                 ///< samples, [s], strictly increasing
  Eigen::MatrixXd data;              ///< columns.size() x samples, one column per sample (NaN = missing)
  std::vector<int> lines;            ///< samples, file line of each sample (1-based)
  int missing_values = 0;            ///< NaN / empty entries in data
  bool truncated_last_line = false;  ///< a cut-off last line was dropped
  int samples() const { return static_cast<int>(t.size()); }
  /// Index into columns (and rows of data), −1 if absent.
  int column_index(std::string_view name) const;
};

/// Parses CSV text; `source` names it in errors. Throws InputError.
Log parse_log_csv(const std::string& text, const std::string& source);
/// Reads and parses a file. Throws InputError(path, ...) if it cannot be read or parsed.
Log read_log_csv(const std::string& path);

/// A matrix as CSV text (`source` names it in errors): one row per line, numbers separated by
/// commas (spaces and tabs around them ignored, CRLF accepted), every row the same length; blank
/// lines and lines starting with '#' are skipped. Every value must be a finite number. Errors
/// are InputError("<source>:<line>", "column 2: 'nan' is not a finite number") and the like
/// (empty field, not a number, a row of another length), or InputError(source, ...) when there
/// is no row.
Eigen::MatrixXd parse_matrix_csv(const std::string& text, const std::string& source);

}  // namespace mpc
