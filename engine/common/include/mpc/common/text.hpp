#pragma once
// Strict number parsing for the text readers (CSV, Matrix Market, meta files).
#include <string_view>

namespace mpc {

/// The whole of `s` as a double (an optional leading '+'; "inf" and "nan" parse); false if `s`
/// is empty or anything but one number.
bool parse_double(std::string_view s, double& v);
/// The whole of `s` as an integer (an optional leading '+'); false otherwise.
bool parse_integer(std::string_view s, long long& v);

}  // namespace mpc
