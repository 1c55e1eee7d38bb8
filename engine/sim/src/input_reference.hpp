#pragma once
// The input part of a reference: u_ref(t) is the operating input except for the inputs that
// reference.inputs sets (a constant, or a reference kind of its own driving that input).
#include <memory>
#include <string>
#include <vector>

#include "mpc/sim/reference.hpp"

namespace mpc {

/// A state reference made by kind (make_reference without the input part).
std::unique_ptr<Reference> make_state_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names,
                                                const std::string& source_dir);

/// `states` with u_ref from c.inputs over the operating input. Throws InputError naming
/// reference.inputs.<input> for an unknown input or a bad signal.
std::unique_ptr<Reference> with_input_reference(std::unique_ptr<Reference> states, const ReferenceConfig& c,
                                                const std::vector<std::string>& input_names,
                                                const Eigen::VectorXd& operating_input, const std::string& source_dir);

}  // namespace mpc
