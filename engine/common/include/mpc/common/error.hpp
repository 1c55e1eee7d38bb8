#pragma once
// The exception types the edges throw; the command line maps each to its exit code (README
// "Limits and exit codes").
//   InputError: bad input (YAML, CSV, SQLite, CLI, API misuse). The message names the key path
//     or column and, where it can, the fix:  throw InputError("controller.Q", "expected 4 entries, got 3");
//   BusyError: the input was fine but a resource is held elsewhere (a store another process has
//     locked past the wait); trying again later can succeed.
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

class BusyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mpc
