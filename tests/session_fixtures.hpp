#pragma once
// Sessions built in code, so engine tests do not depend on the YAML reader.
#include <cmath>

#include "mpc/session/session.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here assigning the sessions' strings.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace mpc::test {

/// The shipped Tumbller sine session (sessions/tumbller_sine.yaml), in code.
inline Session tumbller_sine_session() {
  Session s;
  s.name = "Tumbller sine tracking";
  s.model = "tumbller";
  s.controller.dt = 0.01;
  s.controller.horizon = 20;
  s.controller.Q = Eigen::Vector4d(1000, 0.1, 3, 0.1).asDiagonal();
  s.controller.QN = 10 * s.controller.Q;
  s.controller.R = Eigen::MatrixXd::Constant(1, 1, 0.1);
  const double inf = std::numeric_limits<double>::infinity();
  s.controller.state_min = {-inf, -1, -M_PI / 2, -inf};
  s.controller.state_max = {inf, 1, M_PI / 2, inf};
  s.controller.input_min = {-1};
  s.controller.input_max = {1};
  s.controller.solver.admm.eps_abs = 1e-4;
  s.controller.solver.admm.eps_rel = 1e-4;
  s.reference.kind = "sine";
  s.reference.state = "x";
  s.reference.params = {{"amplitude", 0.3}, {"omega", 0.8}};
  s.simulation.duration = 10;
  s.simulation.initial_state = {0, 0, 0, 0};
  return s;
}

}  // namespace mpc::test

#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic pop
#endif
