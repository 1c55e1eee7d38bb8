#pragma once
// Reference trajectories r(t) for the states (and u_ref(t) for the inputs). A reference
// need not be dynamically feasible.
#include <Eigen/Dense>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mpc {

/// Session description of a reference (session key `reference:`).
///   kind: constant | sine | step | ramp | square | sawtooth      (one state, `state`)
///         circle | spiral | out_and_back | racetrack              (several states, `states`)
///         csv                                                     (columns named after states, `file`)
///   state: the state a scalar signal drives (name), others follow `base`
///   states: the states a path drives, in the kind's axis order, positions then (optionally)
///           velocities: circle, racetrack [x, y] or [x, y, vx, vy]; spiral [x, y, z] or
///           [x, y, z, vx, vy, vz]; out_and_back [x], [x, y], [x, y, vx, vy] (or [x, vx] with
///           axes: 1). Listed velocity states get the path's analytic velocity. Others follow `base`.
///   file: csv kind: a CSV file (time column first, then one column per driven state, named
///         after the state, any subset); linear in time, ends held; every value must be a
///         finite number. Relative paths resolve against the session file's directory.
///   params: per kind (reference_kind_info() lists them with units), e.g. sine {amplitude,
///           omega [rad/s], phase [rad], offset}, step {time [s], size, initial}, circle {radius,
///           period | omega, center_x, center_y, phase, time}
///   base: nx values for the other states (empty = zeros); path centres/starts default to the
///         base values of their states
///   inputs: u_ref per input (absolute values), a constant or a reference of its own whose
///         `state` is the input; inputs not listed follow the model's operating input (hover
///         thrust, cruise voltage)
struct InputReference;
struct ReferenceConfig {
  std::string kind = "constant";
  std::string state;
  std::vector<std::string> states;
  std::string file;
  std::map<std::string, double> params;
  std::vector<double> base;
  std::vector<InputReference> inputs;
};

/// reference.inputs.<input>: a constant, or any kind driving that input (its `state` is the input).
struct InputReference {
  std::string input;
  bool constant = true;
  double value = 0.0;      ///< constant: u_ref of the input
  ReferenceConfig signal;  ///< otherwise: the kind and its parameters (base = the operating input)
};

class Reference {
 public:
  virtual ~Reference() = default;
  /// r(t), nx. No allocation.
  virtual void state(double t, Eigen::Ref<Eigen::VectorXd> r) const = 0;
  /// u_ref(t), nu (default zero). No allocation.
  virtual void input(double t, Eigen::Ref<Eigen::VectorXd> u) const {
    (void)t;
    u.setZero();
  }
};

/// One parameter of a reference kind (what the GUI lists next to the kind).
struct ReferenceParamInfo {
  std::string name;
  std::string unit;  ///< "s", "m", "m/s", "rad", "" (state units or dimensionless)
  bool required = false;
  std::string description;  ///< one line, with the default when optional
};

/// A reference kind: the states it drives and its parameters.
struct ReferenceKindInfo {
  std::string kind;
  std::string drives;   ///< "state" | "states: [x, y] or [x, y, vx, vy]" | "file" | ""
  std::string summary;  ///< one line: r(t) in words
  std::vector<ReferenceParamInfo> params;
  std::vector<std::string> param_names() const;
};

/// Kinds make_reference knows (names, in display order).
std::vector<std::string> reference_kinds();
/// Each kind with its driven states and parameters (names, units, required, description).
const std::vector<ReferenceKindInfo>& reference_kind_info();
/// Throws InputError("reference.<key>") for an unknown kind, state, parameter or a bad size.
/// `source_dir` resolves a relative `file` (the session file's directory; "" = working directory).
/// u_ref is `operating_input` (nu entries) except for the inputs config.inputs sets.
std::unique_ptr<Reference> make_reference(const ReferenceConfig& config, const std::vector<std::string>& state_names,
                                          const std::vector<std::string>& input_names,
                                          const Eigen::VectorXd& operating_input, const std::string& source_dir = "");
/// The same with nu unnamed inputs (u0, u1, ...) whose operating input is zero.
std::unique_ptr<Reference> make_reference(const ReferenceConfig& config, const std::vector<std::string>& state_names,
                                          int nu, const std::string& source_dir = "");

/// Fill the window r_0..r_N at t, t + dt, ..., (nx x (N+1)) and u_ref (nu x N). No allocation.
void sample_window(const Reference& ref, double t, double dt, Eigen::Ref<Eigen::MatrixXd> x_ref,
                   Eigen::Ref<Eigen::MatrixXd> u_ref);

}  // namespace mpc
