#pragma once
// The window backend (GLFW); only the mpcstudio app links it.
#include <memory>

#include "backend.hpp"

namespace mpc::gui {

std::unique_ptr<Backend> make_glfw_backend();

}  // namespace mpc::gui
