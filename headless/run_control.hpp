#pragma once
// Long runs on the command line: a progress line on a terminal and Ctrl+C that stops the run
// after the current step, keeping what was done (the caller writes the outputs, then exits 130).
#include <string>

#include "mpc/sim/simulator.hpp"

namespace mpc::cli {

/// While alive, SIGINT (Ctrl+C) sets a flag instead of killing the process; a second Ctrl+C
/// kills it as usual. The previous handler comes back on destruction.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  /// A RunControl that stops on Ctrl+C and, when stderr is a terminal, redraws a progress line
  /// ("label: step 1200 of 100000 (1 %)") at most twice a second once the run has taken a second.
  /// With `progress_lines` the progress goes to stderr as whole lines whatever stderr is: the
  /// first at once, then one every half second.
  RunControl control(const std::string& label, bool progress_lines = false) const;
  bool interrupted() const;
};

/// Writes text to the file (atomically) or, for "-", to stdout.
void write_output(const std::string& path, const std::string& text);

}  // namespace mpc::cli
