#pragma once
// The studio's whole frame: prepare (re-simulate when the edited session changed), then
// draw every visible panel into a docked layout computed from the display size.
#include "gui_state.hpp"

namespace mpc::gui {

/// One frame of UI for `state` (call between Backend::new_frame() and Backend::render()).
void draw_studio(GuiState& state);

}  // namespace mpc::gui
