// Names, units, operating points and finiteness checks of user models (user_model_common.hpp).
#include "user_model_common.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>

#include "mpc/common/error.hpp"

namespace mpc {

std::vector<std::string> signal_names(const std::vector<SignalInfo>& signals) {
  std::vector<std::string> out;
  for (const SignalInfo& s : signals) out.push_back(s.name);
  return out;
}

std::vector<std::string> signal_units(const std::vector<SignalInfo>& signals) {
  std::vector<std::string> out;
  for (const SignalInfo& s : signals) out.push_back(s.unit);
  return out;
}

namespace user_model_detail {
namespace {

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char ch : s)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_')) return false;
  return true;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

void require_finite(const Eigen::MatrixXd& m, const std::string& where) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (std::isfinite(m(i, j))) continue;
      char buf[160];
      std::snprintf(
          buf, sizeof buf, "entry (%ld, %ld) (row %ld, column %ld) is %g; every entry must be a finite number",
          static_cast<long>(i), static_cast<long>(j), static_cast<long>(i + 1), static_cast<long>(j + 1), m(i, j));
      throw InputError(where, buf);
    }
  }
}

std::vector<std::string> names_or_numbered(const std::vector<std::string>& given, int n, const char* prefix,
                                           const std::string& where, const char* what) {
  if (given.empty()) {
    std::vector<std::string> out;
    for (int i = 0; i < n; ++i) out.push_back(prefix + std::to_string(i));
    return out;
  }
  if (static_cast<int>(given.size()) != n) {
    throw InputError(where, "expected " + std::to_string(n) + " names (one per " + what + "), got " +
                                std::to_string(given.size()) + ": " + join(given));
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < given.size(); ++i) {
    const std::string at = where + "[" + std::to_string(i) + "]";
    if (!is_identifier(given[i]))
      throw InputError(at, "'" + given[i] + "' is not a name; use letters, digits and _ (starting with a letter)");
    if (!seen.insert(given[i]).second) throw InputError(at, "'" + given[i] + "' is listed twice; names must differ");
  }
  return given;
}

std::vector<std::string> units_or_blank(const std::vector<SignalInfo>& signals, int n) {
  if (static_cast<int>(signals.size()) != n) return std::vector<std::string>(static_cast<std::size_t>(n));
  return signal_units(signals);
}

Eigen::VectorXd operating_vector(const std::vector<double>& given, int n, const std::string& where,
                                 const std::vector<std::string>& names, const char* what) {
  if (given.empty()) return Eigen::VectorXd::Zero(n);
  if (static_cast<int>(given.size()) != n) {
    throw InputError(where, "expected " + std::to_string(n) + " entries (one per " + what + ": " + join(names) +
                                "), got " + std::to_string(given.size()));
  }
  Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(given.data(), n);
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v(i)))
      throw InputError(where + "[" + std::to_string(i) + "]", "expected a finite number (" + names[i] + ")");
  }
  return v;
}

}  // namespace user_model_detail
}  // namespace mpc
