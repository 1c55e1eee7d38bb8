// Matrix Market parsing with file:line errors (see mpc/common/matrix_market.hpp).
#include "mpc/common/matrix_market.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <string_view>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/text.hpp"

namespace mpc {
namespace {

std::string at(const std::string& path, int line) { return path + ":" + std::to_string(line); }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t b = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

std::string number_word(std::size_t k) { return k == 1 ? "number" : "numbers"; }

const char* const kHeaderHelp =
    "expected the header '%%MatrixMarket matrix coordinate real general' (or 'symmetric', or 'array real "
    "general')";

/// The lines of a text one at a time (without '\n' or a trailing '\r'), counting them from 1.
class LineReader {
 public:
  explicit LineReader(const std::string& text) : text_(text) {}
  /// The next line, or false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string::npos) end = text_.size();
    line = std::string_view(text_).substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++line_no_;
    return true;
  }
  int line_number() const { return line_no_; }  ///< of the last line read (0 before any)
  /// How many lines next() can still return.
  long long lines_left() const {
    if (pos_ >= text_.size()) return 0;
    const auto newlines = std::count(text_.begin() + static_cast<std::ptrdiff_t>(pos_), text_.end(), '\n');
    return static_cast<long long>(newlines) + (text_.back() == '\n' ? 0 : 1);
  }

 private:
  const std::string& text_;
  std::size_t pos_ = 0;
  int line_no_ = 0;
};

/// Where the next array value goes and whether values are kept (false once the size line has
/// declared more values than the text has lines: the count still runs, to report the end).
struct ArrayCursor {
  long long row = 0, col = 0;
  bool store = true;
};

/// Line 1: '%%MatrixMarket matrix coordinate|array real|integer|double general|symmetric'; sets
/// out.coordinate and out.symmetric.
void read_header(std::string_view line, const std::string& path, MatrixMarketFile& out) {
  const auto tok = split(line);
  if (tok.size() != 5 || lower(std::string(tok[0])) != "%%matrixmarket" || lower(std::string(tok[1])) != "matrix")
    throw InputError(at(path, 1), std::string(kHeaderHelp) + ", got '" + std::string(line) + "'");
  const std::string format = lower(std::string(tok[2])), field = lower(std::string(tok[3])),
                    symmetry = lower(std::string(tok[4]));
  if (format != "coordinate" && format != "array")
    throw InputError(at(path, 1), "format '" + std::string(tok[2]) + "' is not supported (coordinate or array)");
  if (field != "real" && field != "integer" && field != "double")
    throw InputError(at(path, 1), "field '" + std::string(tok[3]) + "' is not supported (real or integer)");
  out.coordinate = format == "coordinate";
  if (symmetry == "symmetric") {
    out.symmetric = true;
  } else if (symmetry != "general") {
    throw InputError(at(path, 1), "symmetry '" + std::string(tok[4]) + "' is not supported (general or symmetric)");
  }
}

/// The size line (the first line that is neither a comment nor blank): rows, columns and, for
/// coordinate, entries. Sets out.rows, out.cols, out.size_line and makes room for the values
/// (for no more than the lines left); returns the number of value lines that must follow.
long long read_size_line(LineReader& lines, const std::string& path, const MatrixMarketOptions& options,
                         MatrixMarketFile& out, ArrayCursor& cursor) {
  std::string_view line;
  std::vector<std::string_view> tok;
  for (;;) {
    if (!lines.next(line))
      throw InputError(at(path, lines.line_number() + 1), "unexpected end of file: expected the size line");
    tok = split(line);
    if (!tok.empty() && tok[0].front() != '%') break;
  }
  const int line_no = lines.line_number();
  out.size_line = line_no;
  const std::size_t n_size = out.coordinate ? 3 : 2;
  if (tok.size() != n_size)
    throw InputError(at(path, line_no), "size line: expected " + std::to_string(n_size) + " numbers (" +
                                            (out.coordinate ? "rows columns entries" : "rows columns") + "), got " +
                                            std::to_string(tok.size()));
  long long sizes[3] = {0, 0, 0};
  for (std::size_t k = 0; k < n_size; ++k) {
    if (!parse_integer(tok[k], sizes[k]) || sizes[k] < 0)
      throw InputError(at(path, line_no), "size line: '" + std::string(tok[k]) + "' is not a non-negative integer");
  }
  out.rows = sizes[0];
  out.cols = sizes[1];
  constexpr long long kMaxDim = 2'000'000'000;
  if (out.rows > kMaxDim || out.cols > kMaxDim) throw InputError(at(path, line_no), "size line: dimension too large");
  if (options.max_dense_entries > 0 && out.rows * out.cols > options.max_dense_entries)
    throw InputError(at(path, line_no), "size line: " + std::to_string(out.rows) + " x " + std::to_string(out.cols) +
                                            " is too large (at most " + std::to_string(options.max_dense_entries) +
                                            " entries)");
  if (out.symmetric && out.rows != out.cols)
    throw InputError(at(path, line_no), "a symmetric matrix must be square, got " + std::to_string(out.rows) + " x " +
                                            std::to_string(out.cols));
  const long long expected =
      out.coordinate ? sizes[2] : (out.symmetric ? out.rows * (out.rows + 1) / 2 : out.rows * out.cols);
  if (out.coordinate && expected > out.rows * out.cols)
    throw InputError(at(path, line_no), "size line: " + std::to_string(expected) + " entries do not fit in " +
                                            std::to_string(out.rows) + " x " + std::to_string(out.cols));
  // Each value needs a line: never make room for more values than there are lines left.
  const long long room = std::min(expected, lines.lines_left());
  if (out.coordinate) {
    out.entries.reserve(static_cast<std::size_t>(room));
  } else if (room == expected) {
    out.dense.resize(out.rows, out.cols);
  } else {
    cursor.store = false;
  }
  return expected;
}

/// Value line number `count` (0-based) on line `line_no`: 'row column value' (coordinate,
/// 1-based indices in range, finite value) or 'value' (array, column-major — the lower triangle
/// only when symmetric; ±inf if allowed). NaN is always an error.
void read_value_line(const std::vector<std::string_view>& tok, const std::string& path, int line_no,
                     const MatrixMarketOptions& options, MatrixMarketFile& out, ArrayCursor& cursor) {
  const std::size_t n_tok = out.coordinate ? 3 : 1;
  if (tok.size() != n_tok)
    throw InputError(at(path, line_no), "expected " + std::to_string(n_tok) + " " + number_word(n_tok) + ", got " +
                                            std::to_string(tok.size()));
  double v = 0.0;
  const std::string_view vs = tok[n_tok - 1];
  if (!parse_double(vs, v)) throw InputError(at(path, line_no), "'" + std::string(vs) + "' is not a number");
  if (std::isnan(v)) throw InputError(at(path, line_no), "value is NaN");
  if (std::isinf(v) && (out.coordinate || !options.allow_infinite))
    throw InputError(at(path, line_no), "value '" + std::string(vs) + "' is not finite");
  if (!out.coordinate) {
    if (cursor.store) {
      const auto i = static_cast<Eigen::Index>(cursor.row), j = static_cast<Eigen::Index>(cursor.col);
      out.dense(i, j) = v;
      if (out.symmetric) out.dense(j, i) = v;
    }
    if (++cursor.row == out.rows) {
      ++cursor.col;
      cursor.row = out.symmetric ? cursor.col : 0;
    }
    return;
  }
  long long ij[2];
  const char* what[2] = {"row", "column"};
  const long long lim[2] = {out.rows, out.cols};
  for (int k = 0; k < 2; ++k) {
    if (!parse_integer(tok[static_cast<std::size_t>(k)], ij[k]))
      throw InputError(at(path, line_no), std::string(what[k]) + " index '" +
                                              std::string(tok[static_cast<std::size_t>(k)]) + "' is not an integer");
    if (ij[k] < 1 || ij[k] > lim[k])
      throw InputError(at(path, line_no), std::string(what[k]) + " index " + std::to_string(ij[k]) +
                                              " out of range 1.." + std::to_string(lim[k]));
  }
  out.entries.push_back({static_cast<int>(ij[0] - 1), static_cast<int>(ij[1] - 1), v, line_no});
}

}  // namespace

MatrixMarketFile parse_matrix_market_text(const std::string& text, const std::string& path,
                                          const MatrixMarketOptions& options) {
  MatrixMarketFile out;
  LineReader lines(text);
  std::string_view line;
  if (!lines.next(line)) throw InputError(at(path, 1), std::string("empty file; ") + kHeaderHelp);
  read_header(line, path, out);
  ArrayCursor cursor;
  const long long expected = read_size_line(lines, path, options, out, cursor);
  long long count = 0;
  while (lines.next(line)) {
    const std::vector<std::string_view> tok = split(line);
    if (tok.empty() || tok[0].front() == '%') continue;
    if (count == expected)
      throw InputError(at(path, lines.line_number()), "more entries than the " + std::to_string(expected) +
                                                          " the size line (line " + std::to_string(out.size_line) +
                                                          ") declares");
    read_value_line(tok, path, lines.line_number(), options, out, cursor);
    ++count;
  }
  if (count < expected)
    throw InputError(at(path, lines.line_number() + 1),
                     "unexpected end of file: expected " + std::to_string(expected) + " entries, got " +
                         std::to_string(count) + " (the size line, line " + std::to_string(out.size_line) +
                         ", declares " + std::to_string(out.rows) + " x " + std::to_string(out.cols) +
                         (out.symmetric && !out.coordinate ? ", symmetric" : "") + ")");
  return out;
}

MatrixMarketFile load_matrix_market(const std::string& path, const MatrixMarketOptions& options) {
  return parse_matrix_market_text(read_file(path), path, options);
}

void sort_matrix_market_entries(std::vector<MatrixMarketEntry>& entries, const std::string& path, bool symmetric) {
  using Entry = MatrixMarketEntry;
  std::stable_sort(entries.begin(), entries.end(),
                   [](const Entry& a, const Entry& b) { return a.col != b.col ? a.col < b.col : a.row < b.row; });
  for (std::size_t k = 1; k < entries.size(); ++k) {
    const Entry& a = entries[k - 1];
    const Entry& b = entries[k];
    if (a.row == b.row && a.col == b.col) {
      const Entry& later = a.line > b.line ? a : b;
      const Entry& earlier = a.line > b.line ? b : a;
      throw InputError(
          at(path, later.line),
          "duplicate entry (" + std::to_string(later.row + 1) + ", " + std::to_string(later.col + 1) +
              "), also on line " + std::to_string(earlier.line) +
              (symmetric ? " (a 'symmetric' file stores one triangle; write 'general' to store both)" : ""));
    }
  }
}

Eigen::MatrixXd matrix_market_dense(MatrixMarketFile file, const std::string& path) {
  if (!file.coordinate) return std::move(file.dense);
  if (file.symmetric) {
    // Either triangle: (i, j) and (j, i) are the same entry.
    for (MatrixMarketEntry& e : file.entries)
      if (e.row < e.col) std::swap(e.row, e.col);
  }
  sort_matrix_market_entries(file.entries, path, file.symmetric);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(file.rows, file.cols);
  for (const MatrixMarketEntry& e : file.entries) {
    D(e.row, e.col) = e.value;
    if (file.symmetric) D(e.col, e.row) = e.value;
  }
  return D;
}

std::pair<long long, long long> read_matrix_market_size(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open");
  // Header, then comments and blank lines, then the size line; the entries are not read.
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto tok = split(line);
    if (line_no == 1 || tok.empty() || tok[0].front() == '%') continue;
    long long r = 0, c = 0;
    if (tok.size() < 2 || !parse_integer(tok[0], r) || !parse_integer(tok[1], c) || r < 0 || c < 0)
      throw InputError(at(path, line_no), "size line: expected 'rows columns ...', got '" + line + "'");
    return {r, c};
  }
  throw InputError(at(path, line_no + 1), "unexpected end of file: expected the size line");
}

}  // namespace mpc
