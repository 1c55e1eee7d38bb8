// QP sequence folders: Matrix Market reading (through the common parser, with file:line errors)
// and writing (17 digits).
#include "mpc/io/qp_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string_view>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/matrix_market.hpp"
#include "mpc/common/text.hpp"

namespace mpc {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Reading

using Entry = MatrixMarketEntry;
using Parsed = MatrixMarketFile;

std::string at(const std::string& path, int line) { return path + ":" + std::to_string(line); }

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string short_fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// Rows and columns a QP folder's matrix may declare: its column offsets are allocated from the
/// size line, so a tiny file must not be able to ask for gigabytes.
constexpr long long kMaxQpDimension = 100000000;

/// Compressed CSC from entries (any order). Duplicates are errors naming both lines.
SparseMatrix to_csc(long long rows, long long cols, std::vector<Entry> entries, const std::string& path,
                    bool symmetric = false) {
  if (rows > kMaxQpDimension || cols > kMaxQpDimension) {
    throw InputError(path, "the size line declares a " + std::to_string(rows) + " x " + std::to_string(cols) +
                               " matrix; a QP folder's matrices may have at most " + std::to_string(kMaxQpDimension) +
                               " rows and columns (check the size line)");
  }
  sort_matrix_market_entries(entries, path, symmetric);
  SparseMatrix M(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  M.resizeNonZeros(static_cast<Eigen::Index>(entries.size()));
  int* outer = M.outerIndexPtr();
  int* inner = M.innerIndexPtr();
  double* values = M.valuePtr();
  std::fill(outer, outer + cols + 1, 0);
  for (const Entry& e : entries) ++outer[e.col + 1];
  for (long long j = 0; j < cols; ++j) outer[j + 1] += outer[j];
  for (std::size_t k = 0; k < entries.size(); ++k) {
    inner[k] = entries[k].row;
    values[k] = entries[k].value;
  }
  return M;
}

/// "(1e+20 and beyond is infinite)": how a QP reads large magnitudes.
std::string infinite_note() { return "(" + short_fmt(kInfinity) + " and beyond is infinite)"; }

/// Throws InputError("<path>:<line>") for an entry of P or A that is not qp_finite.
void check_coefficients(const std::vector<Entry>& entries, const std::string& path) {
  for (const Entry& e : entries) {
    if (qp_finite(e.value)) continue;
    throw InputError(at(path, e.line), "value " + short_fmt(e.value) + ": a coefficient must be below " +
                                           short_fmt(kInfinity) + " in magnitude " + infinite_note());
  }
}

Parsed parse_file(const std::string& path, bool allow_infinite) {
  MatrixMarketOptions options;
  options.allow_infinite = allow_infinite;
  return load_matrix_market(path, options);
}

MatrixMarket to_public(Parsed p, const std::string& path) {
  MatrixMarket m;
  m.coordinate = p.coordinate;
  m.symmetric = p.symmetric;
  if (p.coordinate) {
    m.sparse = to_csc(p.rows, p.cols, std::move(p.entries), path);
  } else {
    m.dense = std::move(p.dense);
  }
  return m;
}

SparseMatrix upper_from_parsed(Parsed p, const std::string& path) {
  if (!p.coordinate) throw InputError(at(path, 1), "P must be a 'coordinate' matrix");
  if (p.rows != p.cols)
    throw InputError(at(path, p.size_line),
                     "P must be square, got " + std::to_string(p.rows) + " x " + std::to_string(p.cols));
  check_coefficients(p.entries, path);
  if (p.symmetric) {
    // Either triangle: each entry (i, j) goes to (min, max). Both (i, j) and (j, i) is a duplicate.
    for (Entry& e : p.entries)
      if (e.row > e.col) std::swap(e.row, e.col);
    return to_csc(p.rows, p.cols, std::move(p.entries), path, true);
  }
  // General: both triangles must agree; the upper one is kept.
  std::vector<Entry> all = p.entries;
  SparseMatrix full = to_csc(p.rows, p.cols, std::move(all), path);
  auto value_at = [&](int i, int j, bool& found) {
    const int* inner = full.innerIndexPtr();
    const int b = full.outerIndexPtr()[j], e = full.outerIndexPtr()[j + 1];
    const int* it = std::lower_bound(inner + b, inner + e, i);
    found = it != inner + e && *it == i;
    return found ? full.valuePtr()[it - inner] : 0.0;
  };
  std::vector<Entry> upper;
  upper.reserve(p.entries.size());
  for (const Entry& e : p.entries) {
    if (e.row == e.col) {
      upper.push_back(e);
      continue;
    }
    bool found = false;
    const double mirror = value_at(e.col, e.row, found);
    const double tol = 1e-10 * std::max(std::abs(e.value), std::abs(mirror));
    if (std::abs(e.value - mirror) > tol) {
      const std::string here =
          "P(" + std::to_string(e.row + 1) + ", " + std::to_string(e.col + 1) + ") = " + fmt(e.value);
      const std::string there = "P(" + std::to_string(e.col + 1) + ", " + std::to_string(e.row + 1) + ")";
      throw InputError(at(path, e.line),
                       "not symmetric: " + here + " but " + there + (found ? " = " + fmt(mirror) : " is not stored"));
    }
    if (e.row < e.col) upper.push_back(e);
  }
  return to_csc(p.rows, p.cols, std::move(upper), path);
}

Eigen::MatrixXd dense_from_parsed(Parsed p, const std::string& path) {
  if (p.coordinate && p.symmetric)
    throw InputError(at(path, 1), "expected an 'array' (or 'general') matrix, got 'symmetric'");
  return matrix_market_dense(std::move(p), path);
}

double canonical_bound(double v) { return v >= kInfinity ? kInfiniteBound : (v <= -kInfinity ? -kInfiniteBound : v); }

std::string join(const std::string& dir, const char* file) { return (fs::path(dir) / file).string(); }

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

/// The files of a QP folder.
struct QpFiles {
  std::string P, A, q, l, u;
  explicit QpFiles(const std::string& dir)
      : P(join(dir, "P.mtx")),
        A(join(dir, "A.mtx")),
        q(join(dir, "q.mtx")),
        l(join(dir, "l.mtx")),
        u(join(dir, "u.mtx")) {}
};

std::string size_text(long long rows, long long cols) { return std::to_string(rows) + " x " + std::to_string(cols); }

/// A.mtx: coordinate general, one column per variable of P.
SparseMatrix read_constraint_matrix(const std::string& path, const SparseMatrix& P) {
  Parsed a = parse_file(path, false);
  if (!a.coordinate) throw InputError(at(path, 1), "A must be a 'coordinate' matrix");
  if (a.symmetric) throw InputError(at(path, 1), "A must be 'general', got 'symmetric'");
  if (a.cols != P.cols())
    throw InputError(at(path, a.size_line), "expected " + std::to_string(P.cols()) + " columns (P.mtx is " +
                                                size_text(P.rows(), P.cols()) + "), got " + std::to_string(a.cols));
  check_coefficients(a.entries, path);
  return to_csc(a.rows, a.cols, std::move(a.entries), path);
}

/// q.mtx, l.mtx or u.mtx: `rows` rows (what `against` says fixes them), one column per step. The
/// size line is checked before any value is made dense.
Eigen::MatrixXd read_step_columns(const std::string& path, bool bounds, Eigen::Index rows, const std::string& against) {
  MatrixMarketOptions options;
  options.allow_infinite = bounds;
  options.max_dense_entries = kMaxQpDimension;
  Parsed p = load_matrix_market(path, options);
  if (p.rows != rows)
    throw InputError(at(path, p.size_line),
                     "expected " + std::to_string(rows) + " rows (" + against + "), got " + std::to_string(p.rows));
  return dense_from_parsed(std::move(p), path);
}

/// q, l and u with as many columns as the widest of them (the steps), a single column repeated.
void repeat_single_columns(QpSequence& seq, const QpFiles& f) {
  const std::pair<Eigen::MatrixXd*, const std::string*> all[] = {{&seq.q, &f.q}, {&seq.l, &f.l}, {&seq.u, &f.u}};
  const auto widest = std::max_element(std::begin(all), std::end(all),
                                       [](const auto& a, const auto& b) { return a.first->cols() < b.first->cols(); });
  const Eigen::Index K = widest->first->cols();
  if (K == 0) throw InputError(f.q, "no steps (0 columns)");
  const std::string widest_name = fs::path(*widest->second).filename().string();
  for (auto [M, path] : all) {
    if (M->cols() == K) continue;
    if (M->cols() != 1)
      throw InputError(*path, "expected " + std::to_string(K) + " columns (one per step, as " + widest_name +
                                  " has) or 1, got " + std::to_string(M->cols()));
    const Eigen::VectorXd c = M->col(0);
    *M = c.replicate(1, K);
  }
}

/// Every step's q qp_finite and bounds qp_bounds_ok, each message with the value as the file
/// gives it (before infinite bounds become ±1e30).
void check_steps(const QpSequence& seq, const QpFiles& f) {
  auto where = [](Eigen::Index k, Eigen::Index i) {
    return "column " + std::to_string(k + 1) + ", row " + std::to_string(i + 1);
  };
  for (Eigen::Index k = 0; k < seq.q.cols(); ++k) {
    for (Eigen::Index i = 0; i < seq.q.rows(); ++i) {
      const double v = seq.q(i, k);
      if (!qp_finite(v))
        throw InputError(f.q, where(k, i) + ": " + short_fmt(v) + ": a coefficient must be below " +
                                  short_fmt(kInfinity) + " in magnitude " + infinite_note());
    }
    for (Eigen::Index i = 0; i < seq.l.rows(); ++i) {
      const double lo = seq.l(i, k), hi = seq.u(i, k);
      if (lo >= kInfinity)
        throw InputError(f.l, where(k, i) + ": lower bound " + short_fmt(lo) + " is +infinite " + infinite_note());
      if (hi <= -kInfinity)
        throw InputError(f.u, where(k, i) + ": upper bound " + short_fmt(hi) + " is -infinite " + infinite_note());
      if (lo > hi) throw InputError(f.l, where(k, i) + ": l = " + fmt(lo) + " exceeds u = " + fmt(hi));
    }
  }
}

/// meta.txt: `key = value` lines; r (the objective constant) and name are taken, n and m must
/// match the matrices.
void read_meta(const std::string& pm, long long n, long long m, QpSequence& seq) {
  const std::string text = read_file(pm);
  std::size_t b = 0;
  int line_no = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    const std::string line = trim(std::string_view(text).substr(b, e - b));
    b = e + 1;
    ++line_no;
    if (line.empty() || line[0] == '#' || line[0] == '%') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) throw InputError(at(pm, line_no), "expected 'key = value', got '" + line + "'");
    const std::string key = trim(std::string_view(line).substr(0, eq));
    const std::string value = trim(std::string_view(line).substr(eq + 1));
    if (key == "r") {
      if (!parse_double(value, seq.objective_constant) || !std::isfinite(seq.objective_constant))
        throw InputError(at(pm, line_no), "r: expected a finite number, got '" + value + "'");
    } else if (key == "name") {
      if (!value.empty()) seq.name = value;
    } else if (key == "n" || key == "m") {
      long long v = 0;
      if (!parse_integer(value, v))
        throw InputError(at(pm, line_no), key + ": expected an integer, got '" + value + "'");
      const long long actual = key == "n" ? n : m;
      if (v != actual)
        throw InputError(at(pm, line_no), key + " = " + value + " but the matrices give " + std::to_string(actual));
    }
  }
}

std::string comment_lines(const std::string& comment) {
  std::string out;
  std::size_t b = 0;
  while (b < comment.size()) {
    std::size_t e = comment.find('\n', b);
    if (e == std::string::npos) e = comment.size();
    out += "% " + comment.substr(b, e - b) + "\n";
    b = e + 1;
  }
  return out;
}

void append_number(std::string& s, double v) {
  char buf[40];
  const int k = std::snprintf(buf, sizeof buf, "%.17g", v);
  s.append(buf, static_cast<std::size_t>(k));
}

}  // namespace

// -------------------------------------------------------------------------------------------------

MatrixMarket parse_matrix_market(const std::string& text, const std::string& path) {
  MatrixMarketOptions options;
  options.allow_infinite = true;
  return to_public(parse_matrix_market_text(text, path, options), path);
}

MatrixMarket read_matrix_market(const std::string& path) { return to_public(parse_file(path, true), path); }

SparseMatrix read_symmetric_upper(const std::string& path) { return upper_from_parsed(parse_file(path, false), path); }

std::string format_matrix_market(const SparseMatrix& M, bool symmetric, const std::string& comment) {
  std::vector<Entry> entries;
  entries.reserve(static_cast<std::size_t>(M.nonZeros()));
  for (int j = 0; j < M.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(M, j); it; ++it) {
      int i = static_cast<int>(it.row()), jj = static_cast<int>(it.col());
      if (symmetric && i > jj)
        throw InputError("qp.P", "a symmetric matrix is written from its upper triangle; entry (" + std::to_string(i) +
                                     ", " + std::to_string(jj) + ") is below the diagonal");
      if (symmetric) std::swap(i, jj);  // upper (i ≤ j) stored as lower (j, i)
      entries.push_back({i, jj, it.value(), 0});
    }
  if (symmetric)
    std::stable_sort(entries.begin(), entries.end(),
                     [](const Entry& a, const Entry& b) { return a.col != b.col ? a.col < b.col : a.row < b.row; });
  std::string s = std::string("%%MatrixMarket matrix coordinate real ") + (symmetric ? "symmetric" : "general") + "\n";
  s += comment_lines(comment);
  s += std::to_string(M.rows()) + " " + std::to_string(M.cols()) + " " + std::to_string(entries.size()) + "\n";
  s.reserve(s.size() + entries.size() * 40);
  for (const Entry& e : entries) {
    s += std::to_string(e.row + 1);
    s += ' ';
    s += std::to_string(e.col + 1);
    s += ' ';
    append_number(s, e.value);
    s += '\n';
  }
  return s;
}

std::string format_matrix_market(const Eigen::MatrixXd& M, const std::string& comment) {
  std::string s = "%%MatrixMarket matrix array real general\n";
  s += comment_lines(comment);
  s += std::to_string(M.rows()) + " " + std::to_string(M.cols()) + "\n";
  s.reserve(s.size() + static_cast<std::size_t>(M.size()) * 25);
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      append_number(s, M(i, j));
      s += '\n';
    }
  return s;
}

void QpSequence::select_step(int k) {
  if (k < 0 || k >= steps())
    throw InputError("qp_sequence.step",
                     "step " + std::to_string(k) + " out of range 0.." + std::to_string(steps() - 1));
  first.q = q.col(k);
  first.l = l.col(k);
  first.u = u.col(k);
}

QpSequence load_qp_sequence(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, "not a folder (expected P.mtx, A.mtx, q.mtx, l.mtx, u.mtx)");
  const QpFiles f(dir);
  QpSequence seq;
  seq.first.P = read_symmetric_upper(f.P);
  seq.first.A = read_constraint_matrix(f.A, seq.first.P);
  const Eigen::Index n = seq.first.P.rows(), m = seq.first.A.rows();
  const std::string p_size = "P.mtx is " + size_text(n, n), a_size = "A.mtx is " + size_text(m, n);
  seq.q = read_step_columns(f.q, false, n, p_size);
  seq.l = read_step_columns(f.l, true, m, a_size);
  seq.u = read_step_columns(f.u, true, m, a_size);
  repeat_single_columns(seq, f);
  check_steps(seq, f);
  seq.l = seq.l.unaryExpr(&canonical_bound);
  seq.u = seq.u.unaryExpr(&canonical_bound);

  // Optional files.
  const std::string pr = join(dir, "README.txt"), pm = join(dir, "meta.txt");
  if (fs::exists(pr)) seq.readme = read_file(pr);
  seq.name = fs::path(dir).lexically_normal().filename().string();
  if (seq.name.empty()) seq.name = fs::path(dir).lexically_normal().parent_path().filename().string();
  if (fs::exists(pm)) read_meta(pm, n, m, seq);
  seq.first.q = seq.q.col(0);
  seq.first.l = seq.l.col(0);
  seq.first.u = seq.u.col(0);
  try {
    seq.first.validate();
  } catch (const InputError& e) {
    throw InputError(dir, e.what());
  }
  return seq;
}

void write_qp_sequence(const std::string& dir, const QpSequence& seq) {
  const Eigen::Index n = seq.first.P.rows(), m = seq.first.A.rows();
  if (seq.first.P.cols() != n || seq.first.A.cols() != n || seq.q.rows() != n || seq.l.rows() != m ||
      seq.u.rows() != m || seq.l.cols() != seq.q.cols() || seq.u.cols() != seq.q.cols())
    throw InputError("qp_sequence", "inconsistent sizes: P " + std::to_string(seq.first.P.rows()) + " x " +
                                        std::to_string(seq.first.P.cols()) + ", A " + std::to_string(m) + " x " +
                                        std::to_string(seq.first.A.cols()) + ", q/l/u " + std::to_string(seq.q.rows()) +
                                        "/" + std::to_string(seq.l.rows()) + "/" + std::to_string(seq.u.rows()) +
                                        " rows");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create folder: " + ec.message());
  const std::string what = "minimize 1/2 x'Px + q'x + r  s.t.  l <= A x <= u";
  write_file_atomic(
      join(dir, "P.mtx"),
      format_matrix_market(seq.first.P, true, seq.name + ": " + what + "\nP stored as lower triangle (symmetric)"));
  write_file_atomic(join(dir, "A.mtx"), format_matrix_market(seq.first.A, false, seq.name + ": " + what));
  const std::string per_step = "one column per step";
  write_file_atomic(join(dir, "q.mtx"), format_matrix_market(seq.q, seq.name + ": q, " + per_step));
  write_file_atomic(join(dir, "l.mtx"),
                    format_matrix_market(Eigen::MatrixXd(seq.l.unaryExpr(&canonical_bound)),
                                         seq.name + ": l, " + per_step + "; -1e30 means -infinity"));
  write_file_atomic(join(dir, "u.mtx"), format_matrix_market(Eigen::MatrixXd(seq.u.unaryExpr(&canonical_bound)),
                                                             seq.name + ": u, " + per_step + "; 1e30 means +infinity"));
  std::string meta;
  if (!seq.name.empty()) meta += "name = " + seq.name + "\n";
  meta += "n = " + std::to_string(n) + "\nm = " + std::to_string(m) + "\nsteps = " + std::to_string(seq.q.cols()) +
          "\nnnz_P_upper = " + std::to_string(seq.first.P.nonZeros()) +
          "\nnnz_A = " + std::to_string(seq.first.A.nonZeros()) + "\nr = " + fmt(seq.objective_constant) +
          "\ninfinity = 1e+30\n";
  write_file_atomic(join(dir, "meta.txt"), meta);
  if (!seq.readme.empty()) write_file_atomic(join(dir, "README.txt"), seq.readme);
}

std::string describe_mpc_layout(const SparseLayout& L, const std::vector<std::string>& state_names,
                                const std::vector<std::string>& input_names) {
  auto names = [](const std::vector<std::string>& v, int count, const char* fallback) {
    std::string s;
    for (int i = 0; i < count; ++i) {
      if (i) s += ", ";
      s += i < static_cast<int>(v.size()) ? v[static_cast<std::size_t>(i)] : fallback + std::to_string(i);
    }
    return s;
  };
  auto range = [](int b, int len) {
    std::string r = "[";  // appended, not "[" + ...: GCC 12's -Wrestrict misfires on that (bug 105329)
    r += std::to_string(b);
    r += ", ";
    r += std::to_string(b + len - 1);
    return r + "]";
  };
  const std::string xs = names(state_names, L.nx, "x"), us = names(input_names, L.nu, "u");
  std::string s;
  s += "Sparse MPC QP: minimize 1/2 x'Px + q'x  s.t.  l <= A x <= u  (indices below are 0-based).\n";
  s += "nx = " + std::to_string(L.nx) + " (" + xs + "), nu = " + std::to_string(L.nu) + " (" + us +
       "), N = " + std::to_string(L.N) + ", n = " + std::to_string(L.n()) + ", m = " + std::to_string(L.m()) + "\n\n";
  s += "Variables x = [q_0, ..., q_N, u_0, ..., u_{N-1}]:\n";
  for (int k = 0; k <= L.N; ++k) s += "  x" + range(L.state(k), L.nx) + " = q_" + std::to_string(k) + " (" + xs + ")\n";
  for (int k = 0; k < L.N; ++k) s += "  x" + range(L.input(k), L.nu) + " = u_" + std::to_string(k) + " (" + us + ")\n";
  s += "\nRows of A (l = u on equality rows):\n";
  s += "  rows" + range(0, L.nx) + ": q_0 = x_hat (initial state; l = u = the step's state estimate)\n";
  for (int k = 0; k < L.N; ++k)
    s += "  rows" + range((k + 1) * L.nx, L.nx) + ": q_" + std::to_string(k + 1) + " - A q_" + std::to_string(k) +
         " - B u_" + std::to_string(k) + " = c (dynamics)\n";
  for (int k = 1; k <= L.N; ++k)
    s += "  rows" + range(L.state_bound_row(k), L.nx) + ": x_min <= q_" + std::to_string(k) + " <= x_max\n";
  for (int k = 0; k < L.N; ++k)
    s += "  rows" + range(L.input_bound_row(k), L.nu) + ": u_min <= u_" + std::to_string(k) + " <= u_max\n";
  s += "\nP = blkdiag(Q, ..., Q, QN, R, ..., R); q = -(Q r_0, ..., Q r_{N-1}, QN r_N, R u_ref_0, ...):\n"
       "1/2 x'Px + q'x is half the tracking cost up to a constant. Bounds of magnitude 1e30 are infinite.\n";
  return s;
}

}  // namespace mpc
