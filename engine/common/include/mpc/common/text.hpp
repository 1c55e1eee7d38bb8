#pragma once
// Strict number parsing for the text readers (CSV, Matrix Market, meta files), and the
// encoding check every text file passes.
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

}  // namespace mpc
