#pragma once
// Session texts edited for the reader's tests: the shipped Tumbller sine session with one piece
// of text replaced, and the message a text is refused with.
#include <catch2/catch.hpp>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

namespace mpc::test {

/// sessions/tumbller_sine.yaml with the first `from` replaced by `to` (which must be there).
inline std::string tumbller_with(const std::string& from, const std::string& to) {
  std::string text = read_file(source_path("sessions/tumbller_sine.yaml"));
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

/// The InputError parse_session(text, source) throws; fails the test if the text is accepted.
inline std::string refusal(const std::string& text, const std::string& source = "s.yaml") {
  try {
    parse_session(text, source);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("accepted");
  return "";
}

}  // namespace mpc::test
