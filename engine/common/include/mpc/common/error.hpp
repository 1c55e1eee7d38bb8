#pragma once
// One exception type for bad input at the edges (YAML, CSV, SQLite, CLI, API misuse).
// The message names the key path or column and, where it can, the fix:
//   throw InputError("controller.Q", "expected 4 entries, got 3");
#include <stdexcept>
#include <string>

namespace mpc {

class InputError : public std::runtime_error {
 public:
  InputError(std::string where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what), where_(std::move(where)) {}
  /// Key path, column or argument the error is about ("controller.Q", "column ax").
  const std::string& where() const { return where_; }

 private:
  std::string where_;
};

}  // namespace mpc
