// CSV tables with a time column (robot logs, CSV references): a strict reader whose errors name
// file, line and column.
#include "mpc/common/csv.hpp"

#include <cmath>
#include <limits>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/log.hpp"
#include "mpc/common/text.hpp"

namespace mpc {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string where(const std::string& source, int line) { return source + ":" + std::to_string(line); }

std::string column_label(const Log& log, std::size_t field) {
  const std::string& name = field == 0 ? log.time_column : log.columns[field - 1];
  return "column " + std::to_string(field + 1) + " '" + name + "'";
}

bool is_nan_word(std::string_view s) { return s == "nan" || s == "NaN" || s == "NAN" || s == "-nan"; }

}  // namespace

int Log::column_index(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

Log parse_log_csv(const std::string& text, const std::string& source) {
  Log log;
  log.source = source;
  // Split into lines, remembering whether the last one ended with a newline.
  std::vector<std::string_view> lines;
  std::string_view all(text);
  std::size_t start = 0;
  bool last_terminated = true;
  while (start < all.size()) {
    const std::size_t nl = all.find('\n', start);
    if (nl == std::string_view::npos) {
      lines.push_back(all.substr(start));
      last_terminated = false;
      break;
    }
    lines.push_back(all.substr(start, nl - start));
    start = nl + 1;
  }
  // Blank lines at the end are ignored.
  while (!lines.empty() && trim(lines.back()).empty()) {
    lines.pop_back();
    last_terminated = true;
  }
  if (lines.empty()) throw InputError(where(source, 1), "empty log: expected a header row of column names, time first");

  const auto header = split(lines[0]);
  if (header.size() < 2) throw InputError(where(source, 1), "header needs a time column and at least one data column");
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i].empty())
      throw InputError(where(source, 1), "column " + std::to_string(i + 1) + ": empty column name");
    for (std::size_t j = 0; j < i; ++j)
      if (header[j] == header[i])
        throw InputError(where(source, 1), "column " + std::to_string(i + 1) + " '" + std::string(header[i]) +
                                               "': duplicate of column " + std::to_string(j + 1));
  }
  log.time_column = std::string(header[0]);
  for (std::size_t i = 1; i < header.size(); ++i) log.columns.emplace_back(header[i]);
  {
    double dummy = 0.0;
    if (parse_double(header[0], dummy))
      throw InputError(where(source, 1), "column 1: the first row must name the columns, got the number '" +
                                             std::string(header[0]) + "'");
  }

  const std::size_t nc = header.size();
  std::vector<double> values;
  values.reserve((lines.size() - 1) * nc);
  std::vector<double> times;
  for (std::size_t li = 1; li < lines.size(); ++li) {
    const int line_no = static_cast<int>(li) + 1;
    if (trim(lines[li]).empty()) throw InputError(where(source, line_no), "blank line inside the log");
    const auto fields = split(lines[li]);
    if (fields.size() != nc) {
      const bool last = li + 1 == lines.size();
      if (last && !last_terminated && fields.size() < nc) {
        log.truncated_last_line = true;
        log_warning(where(source, line_no) + ": last line is cut off (" + std::to_string(fields.size()) + " of " +
                    std::to_string(nc) + " fields); dropped");
        break;
      }
      throw InputError(where(source, line_no),
                       "expected " + std::to_string(nc) + " fields, got " + std::to_string(fields.size()));
    }
    double t = 0.0;
    if (!parse_double(fields[0], t) || !std::isfinite(t))
      throw InputError(where(source, line_no),
                       column_label(log, 0) + ": time must be a finite number, got '" + std::string(fields[0]) + "'");
    if (!times.empty() && !(t > times.back()))
      throw InputError(where(source, line_no), column_label(log, 0) + ": time must increase, got " +
                                                   std::string(fields[0]) + " after " + std::to_string(times.back()));
    times.push_back(t);
    log.lines.push_back(line_no);
    for (std::size_t f = 1; f < nc; ++f) {
      double v = 0.0;
      if (fields[f].empty() || is_nan_word(fields[f])) {
        v = std::numeric_limits<double>::quiet_NaN();
        ++log.missing_values;
      } else if (!parse_double(fields[f], v) || std::isinf(v)) {
        // A truncated last line whose final field was cut mid-number parses as a number; only
        // a missing field count is detectable, so anything else that is not a number is an error.
        throw InputError(where(source, line_no),
                         column_label(log, f) + ": not a number: '" + std::string(fields[f]) + "'");
      }
      values.push_back(v);
    }
  }
  const int ns = static_cast<int>(times.size());
  log.t = Eigen::Map<const Eigen::VectorXd>(times.data(), ns);
  log.data = Eigen::Map<const Eigen::MatrixXd>(values.data(), static_cast<Eigen::Index>(nc - 1), ns);
  return log;
}

Log read_log_csv(const std::string& path) { return parse_log_csv(read_file(path), path); }

Eigen::MatrixXd parse_matrix_csv(const std::string& text, const std::string& source) {
  std::string_view all(text);
  if (all.substr(0, 3) == "\xEF\xBB\xBF") all.remove_prefix(3);  // a UTF-8 byte order mark
  std::vector<double> values;                                    // row by row
  std::size_t cols = 0;
  int first_row_line = 0, line_no = 0;
  std::size_t start = 0;
  while (start < all.size()) {
    std::size_t nl = all.find('\n', start);
    if (nl == std::string_view::npos) nl = all.size();
    const std::string_view line = trim(all.substr(start, nl - start));
    start = nl + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const auto fields = split(line);
    if (first_row_line == 0) {
      cols = fields.size();
      first_row_line = line_no;
    } else if (fields.size() != cols) {
      throw InputError(where(source, line_no), "expected " + std::to_string(cols) + " numbers (as line " +
                                                   std::to_string(first_row_line) + "), got " +
                                                   std::to_string(fields.size()) + ": every row needs the same length");
    }
    for (std::size_t f = 0; f < fields.size(); ++f) {
      const std::string column = "column " + std::to_string(f + 1) + ": ";
      const std::string_view field = fields[f];
      double v = 0.0;
      if (field.empty())
        throw InputError(where(source, line_no),
                         column + "empty field (numbers are separated by single commas, none at the end)");
      if (!parse_double(field, v)) {
        const bool spaced = field.find_first_of(" \t") != std::string_view::npos;
        throw InputError(where(source, line_no),
                         column + "'" + std::string(field) + "' is not a number" +
                             (spaced                      ? " (separate numbers with commas)"
                              : line_no == first_row_line ? " (a header row of names is not allowed; start it with '#')"
                                                          : ""));
      }
      if (!std::isfinite(v))
        throw InputError(where(source, line_no), column + "'" + std::string(field) + "' is not a finite number");
      values.push_back(v);
    }
  }
  if (cols == 0) throw InputError(source, "no rows of numbers (the file is empty or only comments)");
  const auto rows = static_cast<Eigen::Index>(values.size() / cols);
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), rows, static_cast<Eigen::Index>(cols));
}

}  // namespace mpc
