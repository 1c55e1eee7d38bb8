#pragma once
// The robots shipped in models/, one file each, registered by name.
#include "mpc/model/robot_model.hpp"

namespace mpc {

/// The registry with every model in models/ registered (built once, on first use).
const ModelRegistry& builtin_models();

}  // namespace mpc
