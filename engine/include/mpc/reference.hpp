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
///   states: the states a path drives, in the kind's axis order (circle: [x, y]; spiral:
///           [x, y, z]; out_and_back, racetrack: [x, y]); others follow `base`
///   file: csv kind: a CSV file (time column first, then one column per driven state, named
///         after the state); relative paths resolve against the session file's directory
///   params: per kind, e.g. sine {amplitude, omega [rad/s], phase [rad], offset},
///           step {time [s], size, initial}
///   base: nx values for the other states (empty = zeros)
struct ReferenceConfig {
  std::string kind = "constant";
  std::string state;
  std::vector<std::string> states;
  std::string file;
  std::map<std::string, double> params;
  std::vector<double> base;
};

class Reference {
 public:
  virtual ~Reference() = default;
  /// r(t), nx. No allocation.
  virtual void state(double t, Eigen::Ref<Eigen::VectorXd> r) const = 0;
  /// u_ref(t), nu (default zero). No allocation.
  virtual void input(double t, Eigen::Ref<Eigen::VectorXd> u) const { (void)t; u.setZero(); }
};

/// Kinds make_reference knows, and each kind's parameter names.
std::vector<std::string> reference_kinds();
/// Throws InputError("reference.<key>") for an unknown kind, state, parameter or a bad size.
/// `source_dir` resolves a relative `file` (the session file's directory; "" = working directory).
std::unique_ptr<Reference> make_reference(const ReferenceConfig& config, const std::vector<std::string>& state_names,
                                          int nu, const std::string& source_dir = "");

/// Fill the window r_0..r_N at t, t + dt, ..., (nx x (N+1)) and u_ref (nu x N). No allocation.
void sample_window(const Reference& ref, double t, double dt, Eigen::Ref<Eigen::MatrixXd> x_ref,
                   Eigen::Ref<Eigen::MatrixXd> u_ref);

}  // namespace mpc
