// Names, key paths, numbers and text values as the session file spells them.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>

#include "mpc/common/text.hpp"
#include "mpc/model/robot_model.hpp"
#include "session_yaml.hpp"

namespace mpc::session_yaml {

namespace {

bool is_reserved_word(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  static const std::set<std::string> words = {"true", "false", "yes", "no", "on", "off", "y", "n", "null", "~"};
  return words.count(s) > 0;
}

}  // namespace

std::string join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += sep;
    out += items[i];
  }
  return out;
}

std::string child_path(const std::string& parent, const std::string& key) {
  const std::string shown = printable_excerpt(key);  // a key is quoted in messages as it is written
  return parent.empty() ? shown : parent + "." + shown;
}

std::string index_path(const std::string& parent, std::size_t i) { return parent + "[" + std::to_string(i) + "]"; }

/// Shortest text that reads back to the same double (plain decimals from 1e-5 to 1e16,

std::string format_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[400];
  const double a = std::abs(v);
  const auto fmt = (a == 0.0 || (a >= 1e-5 && a < 1e16)) ? std::chars_format::fixed : std::chars_format::general;
  const auto res = std::to_chars(buf, buf + sizeof buf, v, fmt);
  return std::string(buf, res.ptr);
}

bool parse_double(const std::string& text, double& out) {
  static const std::set<std::string> pos_inf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const std::set<std::string> neg_inf = {"-.inf", "-.Inf", "-.INF"};
  static const std::set<std::string> nan = {".nan", ".NaN", ".NAN"};
  if (pos_inf.count(text)) {
    out = kInf;
    return true;
  }
  if (neg_inf.count(text)) {
    out = -kInf;
    return true;
  }
  if (nan.count(text)) {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  // from_chars also reads "inf" and "nan", which YAML does not: require a digit or a dot.
  const char* lead = (first != last && *first == '-') ? first + 1 : first;
  if (lead == last || !(std::isdigit(static_cast<unsigned char>(*lead)) || *lead == '.')) return false;
  const auto res = std::from_chars(first, last, out, std::chars_format::general);
  return res.ec == std::errc() && res.ptr == last;
}

/// Strict decimal integer (an optional sign and digits).
bool parse_integer(const std::string& text, long long& out) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  if (first == last) return false;
  const auto res = std::from_chars(first, last, out, 10);
  return res.ec == std::errc() && res.ptr == last;
}

std::string format_string(const std::string& s) {
  bool plain =
      !s.empty() && std::isalpha(static_cast<unsigned char>(s.front())) && s.back() != ' ' && !is_reserved_word(s);
  for (std::size_t i = 0; plain && i < s.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(s[i]);
    plain = std::isalnum(ch) || ch == ' ' || ch == '_' || ch == '-' || ch == '.' || ch == ',' || ch == '/' ||
            ch == '(' || ch == ')' || ch == '+' || ch == '=' || ch == ';' || ch == '\'';
  }
  if (plain) return s;
  std::string out = "\"";
  for (const char c : s) {
    const unsigned char ch = static_cast<unsigned char>(c);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (ch < 0x20 || ch == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", ch);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string entries_hint(std::size_t n, const std::vector<std::string>& names, const std::string& what) {
  return std::to_string(n) + " entries (one per " + what + ": " + join(names) + ")";
}

std::string weight_hint(std::size_t n, const std::vector<std::string>& names, const std::string& what) {
  return entries_hint(n, names, what) + " or a " + std::to_string(n) + "x" + std::to_string(n) + " matrix";
}

std::vector<std::string> parameter_names(const RobotModel& robot) {
  std::vector<std::string> names;
  const ModelParameters defaults = robot.default_parameters();
  for (const Parameter& p : defaults.items()) names.push_back(p.name);
  return names;
}

std::vector<std::string> measured_names(const EstimatorConfig& e, const RobotModel& robot) {
  return e.measured.empty() ? robot.state_names : e.measured;
}

std::string format_setting(const SettingInfo& info) {
  switch (info.type) {
    case SettingType::real:
      return format_number(info.value);
    case SettingType::integer:
      return std::to_string(static_cast<long long>(info.value));
    case SettingType::boolean:
      return info.value != 0 ? "true" : "false";
  }
  return format_number(info.value);
}

std::string format_list(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_number(v[i]);
  return out + "]";
}

std::string format_names(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_string(v[i]);
  return out + "]";
}

}  // namespace mpc::session_yaml
