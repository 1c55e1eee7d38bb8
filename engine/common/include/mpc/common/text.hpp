#pragma once
// Strict number parsing for the text readers (CSV, Matrix Market, meta files), the encoding
// check every text file passes, and user text made safe to quote in a message.
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

namespace mpc {

/// The whole of `s` as a double (an optional leading '+'; "inf" and "nan" parse); false if `s`
/// is empty or anything but one number.
bool parse_double(std::string_view s, double& v);
/// The whole of `s` as an integer (an optional leading '+'); false otherwise.
bool parse_integer(std::string_view s, long long& v);

/// "" when `text` is UTF-8 (a leading byte-order mark is fine); otherwise what it looks like
/// and where: "UTF-16 (little-endian byte-order mark)", or "not UTF-8: byte 0xE9 at line 3,
/// column 7 (Latin-1 or Windows-1252?)".
std::string non_utf8_description(std::string_view text);

/// `s` as it may be quoted in an error message: control bytes (ESC, CR, NUL, ...) written as
/// \xNN so they cannot act on a terminal, and text past `max_bytes` cut, saying how long it was
/// ("aaaa... (104857600 bytes)").
std::string printable_excerpt(std::string_view s, std::size_t max_bytes = 80);
/// A whole message made terminal-safe: control bytes other than newline and tab as \xNN, and
/// at most `max_bytes` (a cut message says so).
std::string terminal_safe(std::string_view message, std::size_t max_bytes = 8192);

/// printf-style formatting of one message sentence (cut at 511 bytes).
template <class... Args>
std::string format_text(const char* format, Args... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, format, args...);
  return buf;
}

}  // namespace mpc
