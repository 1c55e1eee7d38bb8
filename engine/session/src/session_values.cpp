// Reading values from the YAML tree of a session: keys, numbers, integers, text, lists, weights
// and matrices, each with errors that name the key path and say what was expected.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <set>

#include "mpc/common/error.hpp"
#include "session_yaml.hpp"

namespace mpc::session_yaml {

/// Throws for duplicate keys, keys that are not plain names and (if `allowed` is not empty)
/// keys not in `allowed`.
void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>& allowed) {
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (!it->first.IsScalar()) {
      throw InputError(path, "keys must be plain names, got " + describe(it->first) + " as a key");
    }
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) {
      throw InputError(child_path(path, key), "duplicate key; keep one of them");
    }
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw InputError(child_path(path, key), "unknown key; expected one of " + join(allowed));
    }
  }
}

YAML::Node require_map(const YAML::Node& node, const std::string& path, const std::string& hint) {
  if (!node.IsMap()) throw InputError(path, "expected a mapping (" + hint + "), got " + describe(node));
  return node;
}

YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& path, const std::string& hint) {
  const YAML::Node node = map[key];
  if (!present(node)) throw InputError(child_path(path, key), "missing; expected " + hint);
  return node;
}

double to_double(const YAML::Node& node, const std::string& path) {
  double v = 0.0;
  if (!node.IsScalar() || !parse_double(node.Scalar(), v)) {
    throw InputError(path, "expected a number, got " + describe(node));
  }
  return v;
}

long long to_integer(const YAML::Node& node, const std::string& path) {
  long long v = 0;
  if (!node.IsScalar() || !parse_integer(node.Scalar(), v)) {
    throw InputError(path, "expected an integer, got " + describe(node));
  }
  return v;
}

int to_int(const YAML::Node& node, const std::string& path) {
  const long long v = to_integer(node, path);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw InputError(path, "integer out of range, got " + describe(node));
  }
  return static_cast<int>(v);
}

bool to_bool(const YAML::Node& node, const std::string& path) {
  bool v = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, v)) {
    throw InputError(path, "expected true or false, got " + describe(node));
  }
  return v;
}

std::string to_string(const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) throw InputError(path, "expected a text value, got " + describe(node));
  return node.Scalar();
}

/// A list of n numbers (±.inf allowed; NaN is rejected later by validation).
std::vector<double> to_vector(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                              const std::string& what) {
  const std::size_t n = names.size();
  if (!node.IsSequence()) {
    throw InputError(path, "expected a list of " + entries_hint(n, names, what) + ", got " + describe(node));
  }
  if (node.size() != n) {
    throw InputError(path, "expected " + entries_hint(n, names, what) + ", got " + std::to_string(node.size()));
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = to_double(node[i], index_path(path, i));
  return out;
}

/// `map[key]` read as a list of one number per name, when the key is present.
void read_list(const YAML::Node& map, const char* key, const std::string& path, std::vector<double>& out,
               const std::vector<std::string>& names, const char* what) {
  if (present(map[key])) out = to_vector(map[key], child_path(path, key), names, what);
}

/// A weight: a diagonal list of n numbers or a full matrix written as n rows of n.
Eigen::MatrixXd to_weight(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                          const std::string& what) {
  const std::size_t n = names.size();
  const std::string hint = weight_hint(n, names, what);
  if (!node.IsSequence()) throw InputError(path, "expected " + hint + ", got " + describe(node));
  std::size_t rows = 0;
  for (std::size_t i = 0; i < node.size(); ++i) rows += node[i].IsSequence() ? 1 : 0;
  const Eigen::Index dim = static_cast<Eigen::Index>(n);
  if (rows == 0) {  // diagonal list
    if (node.size() != n) throw InputError(path, "expected " + hint + ", got " + std::to_string(node.size()));
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(dim, dim);
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      m(k, k) = to_double(node[i], index_path(path, i));
    }
    return m;
  }
  if (rows != node.size()) {
    throw InputError(path, "mixes numbers and rows; write either a diagonal list of " + entries_hint(n, names, what) +
                               " or " + std::to_string(n) + " rows of " + std::to_string(n));
  }
  if (node.size() != n) {
    throw InputError(path, "expected " + hint + ", got a matrix with " + std::to_string(node.size()) + " rows");
  }
  Eigen::MatrixXd m(dim, dim);
  for (std::size_t i = 0; i < n; ++i) {
    const YAML::Node row = node[i];
    const std::string row_path = index_path(path, i);
    if (row.size() != n) {
      throw InputError(row_path, "expected " + std::to_string(n) + " entries in each row of a " + std::to_string(n) +
                                     "x" + std::to_string(n) + " matrix, got " + std::to_string(row.size()));
    }
    for (std::size_t j = 0; j < n; ++j) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = to_double(row[j], index_path(row_path, j));
    }
  }
  return m;
}

/// A list of text values (names).
std::vector<std::string> to_names(const YAML::Node& node, const std::string& path, const std::string& hint) {
  if (!node.IsSequence()) throw InputError(path, "expected a list of " + hint + ", got " + describe(node));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < node.size(); ++i) out.push_back(to_string(node[i], index_path(path, i)));
  return out;
}

/// A rows x cols matrix written as `rows` lists of `cols` numbers (a gain: one row per input).
Eigen::MatrixXd to_matrix(const YAML::Node& node, const std::string& path, const std::vector<std::string>& row_names,
                          const std::string& row_what, const std::vector<std::string>& col_names,
                          const std::string& col_what) {
  const std::size_t rows = row_names.size(), cols = col_names.size();
  const std::string shape =
      std::to_string(rows) + "x" + std::to_string(cols) + " matrix (one row per " + row_what + ")";
  if (!node.IsSequence()) throw InputError(path, "expected a " + shape + ", got " + describe(node));
  bool any_row = false;
  for (std::size_t i = 0; i < node.size(); ++i) any_row = any_row || node[i].IsSequence();
  if (!any_row && node.size() > 0) {
    throw InputError(path, "expected a " + shape + ", got a flat list of " + std::to_string(node.size()) +
                               " numbers; write each row as a list, e.g. [[" + join(col_names) + "]]");
  }
  if (node.size() != rows) {
    throw InputError(
        path, "expected a " + shape + ", got " + std::to_string(node.size()) + (node.size() == 1 ? " row" : " rows"));
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows; ++i) {
    const std::string row_path = index_path(path, i);
    if (!node[i].IsSequence()) {
      throw InputError(row_path, "expected a row of " + entries_hint(cols, col_names, col_what) + " (" + row_what +
                                     " " + row_names[i] + "), got " + describe(node[i]));
    }
    const std::vector<double> row = to_vector(node[i], row_path, col_names, col_what);
    for (std::size_t j = 0; j < cols; ++j) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j];
    }
  }
  return m;
}

}  // namespace mpc::session_yaml
