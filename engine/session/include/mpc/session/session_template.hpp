#pragma once
// A start for a new robot (`mpcstudio-headless new`): the text of a commented, runnable session
// with a model of the user's own, sized to the states and inputs asked for.
#include <string>

namespace mpc {

enum class TemplateKind {
  /// model.kind linear: chains of integrators (position, velocity, ...), one chain per input
  /// (extra inputs act on the chains' last states too), continuous time, ZOH. dt and N grow with
  /// the longest chain; the unconstrained loop is stable for chains of up to 16 states.
  linear,
  /// model.kind nonlinear: damped pendulums (angle, rate) driven by torques, and a damped mass
  /// (velocity) when the number of states is odd, as equations with parameters; the plant
  /// integrates the equations, the MPC plans on their linearization at rest (hanging down).
  /// With fewer inputs than pendulums the first ones get the torques and the springs carry the
  /// rest (their angles are not weighted).
  nonlinear
};

/// The largest state or input count a template is written for.
inline constexpr int kTemplateMaxSize = 64;

/// YAML text of a session that parse_session reads and run_session runs: the model (names with
/// placeholder units, matrices or equations), Q, QN, R, bounds, a solver, a step reference on
/// the first state, no estimator and a 10 s simulation, every key explained in a comment.
/// nx states and nu inputs, each in 1..kTemplateMaxSize; throws InputError("states" or
/// "inputs") otherwise.
std::string session_template(TemplateKind kind, int nx, int nu);

}  // namespace mpc
