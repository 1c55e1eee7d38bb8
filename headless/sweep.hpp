#pragma once
// `mpcstudio-headless sweep`: run a session once per value of one session key and tabulate
// whether each run tracked its reference.
#include <string>
#include <vector>

namespace mpc::cli {

struct SweepArgs {
  std::string session;           ///< session YAML file
  std::string param;             ///< swept key path: reference.size, controller.horizon, controller.Q[0], ...
  double from = 0.0, to = 0.0;   ///< first and last value (inclusive)
  int steps = 2;                 ///< number of values, evenly spaced (≥ 1; 1 = `from` only)
  std::vector<std::string> set;  ///< "KEY=VALUE" overrides applied before the sweep (VALUE is YAML)
  std::string csv;               ///< write the table as CSV, empty = no file
  std::string state;             ///< state judged for tracking (default: the reference's driven state)
  double tolerance = -1.0;       ///< absolute final-error tolerance; < 0 = 5 % of the reference's range
  double bound_tolerance = 0.0;  ///< > 0: a bound excursion up to this much still counts as respected
  double scale = 1.0;            ///< the session gets scale · value (the table shows value), e.g. metres → rad
};

/// Returns 0 after printing the table (failed runs are rows, not an error); throws InputError
/// (exit code 2 in main) for a bad key, value or session.
int cmd_sweep(const SweepArgs& a);

}  // namespace mpc::cli
