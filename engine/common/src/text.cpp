// Strict number parsing and the UTF-8 check (see mpc/common/text.hpp).
#include "mpc/common/text.hpp"

#include <charconv>
#include <cstdio>
#include <system_error>

namespace mpc {

bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

bool parse_integer(std::string_view s, long long& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

namespace {

/// Length of the UTF-8 sequence starting at text[i] (0 if it is not a valid one).
std::size_t utf8_sequence(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned min = 0;
  if ((c & 0xE0) == 0xC0) {
    n = 2;
    min = 0x80;
  } else if ((c & 0xF0) == 0xE0) {
    n = 3;
    min = 0x800;
  } else if ((c & 0xF8) == 0xF0) {
    n = 4;
    min = 0x10000;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  unsigned cp = c & (0x7F >> n);
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;  // overlong, surrogate
  return n;
}

}  // namespace

std::string non_utf8_description(std::string_view text) {
  if (text.size() >= 2 && static_cast<unsigned char>(text[0]) == 0xFF && static_cast<unsigned char>(text[1]) == 0xFE)
    return "UTF-16 (little-endian byte-order mark)";
  if (text.size() >= 2 && static_cast<unsigned char>(text[0]) == 0xFE && static_cast<unsigned char>(text[1]) == 0xFF)
    return "UTF-16 (big-endian byte-order mark)";
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] == '\0') return "UTF-16 or binary (a NUL byte at line " + std::to_string(line) + ")";
    const std::size_t n = utf8_sequence(text, i);
    if (n == 0) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(text[i])));
      return std::string("not UTF-8: byte ") + hex + " at line " + std::to_string(line) + ", column " +
             std::to_string(column) + " (Latin-1 or Windows-1252?)";
    }
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
    i += n;
  }
  return "";
}

namespace {

/// Appends `s` with control bytes as \xNN (newline and tab kept when keep_layout).
void append_escaped(std::string& out, std::string_view s, bool keep_layout) {
  static const char* hex = "0123456789ABCDEF";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c < 0x20 && !(keep_layout && (c == '\n' || c == '\t'))) || c == 0x7F) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 0xF];
    } else {
      out += ch;
    }
  }
}

/// The first at most `max_bytes` of s, not cutting a UTF-8 sequence in two.
std::string_view utf8_prefix(std::string_view s, std::size_t max_bytes) {
  if (s.size() <= max_bytes) return s;
  std::size_t n = max_bytes;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}

}  // namespace

std::string printable_excerpt(std::string_view s, std::size_t max_bytes) {
  std::string out;
  append_escaped(out, utf8_prefix(s, max_bytes), false);
  if (s.size() > max_bytes) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

std::string terminal_safe(std::string_view message, std::size_t max_bytes) {
  std::string out;
  append_escaped(out, utf8_prefix(message, max_bytes), true);
  if (message.size() > max_bytes) out += " ... (message cut: " + std::to_string(message.size()) + " bytes)";
  return out;
}

}  // namespace mpc
