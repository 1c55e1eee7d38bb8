#pragma once
// CSV logs recorded on a robot, and replaying one through an Estimator.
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

class Estimator;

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

/// Which log columns feed the estimator: measurement entry i ← column measurement[i], input
/// entry j ← column input[j] (inputs may be empty for an estimator without input).
struct LogMapping {
  std::vector<std::string> measurement;  ///< ny column names
  std::vector<std::string> input;        ///< nu column names
};

struct ReplayResult {
  Eigen::VectorXd t;           ///< samples, [s]
  Eigen::MatrixXd estimate;    ///< nx x samples, x̂ after each sample's update
  std::vector<char> accepted;  ///< samples, 1 if the update took the sample
  int dropped = 0;             ///< samples the estimator's gate dropped during the replay
  int held_inputs = 0;         ///< input entries that were missing and held at their last value
  double dt_min = 0.0, dt_max = 0.0;  ///< [s] smallest / largest log sample spacing
};

/// Replays a log through an estimator (not reset here: call est.reset(x0, P0) first).
/// Sample 0: update(y_0); sample i ≥ 1: predict(u_{i−1}) then update(y_i), with u held from
/// the previous sample (zero-order hold). The estimator runs at its own fixed period; compare
/// dt_min/dt_max with it. A missing input entry holds its last finite value (0 before any).
/// Throws InputError("<file>:1", "column 'az' not in the log (mapped to measurement 2); ...")
/// for a mapped column that is absent, or if the mapping sizes differ from the estimator's.
ReplayResult replay_estimator(const Log& log, const LogMapping& mapping, Estimator& est);

}  // namespace mpc
