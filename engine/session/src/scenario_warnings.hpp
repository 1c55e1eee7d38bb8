#pragma once
// Tuning problems a scenario is built with and a person should hear of before running it: a
// start outside the state bounds, weights or bounds too far apart for double precision, inputs
// fixed by their bounds, an unconstrained loop that diverges, a terminal weight below the
// stage weight. Each is one sentence in Scenario::warnings naming the keys.
#include "mpc/sim/scenario.hpp"

namespace mpc {

/// Appends the warnings to s.warnings (s.unconstrained_radius is set first).
void add_tuning_warnings(Scenario& s);

}  // namespace mpc
