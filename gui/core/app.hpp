#pragma once
// The studio's whole frame: prepare (re-simulate when the edited session changed), then
// draw every visible panel into a docked layout computed from the display size.
#include "gui_state.hpp"
#include "panels.hpp"

namespace mpc::gui {

/// Where each panel goes for a display size, below a menu bar of height `top`.
struct StudioLayout {
  PanelRect tuning, files, plots, metrics, robot, log;
};

/// Tuning and files on the left, plots in the centre, metrics / robot / log stacked right.
StudioLayout studio_layout(const ImVec2& display, float top, const ViewFlags& view);

/// One frame of UI for `state` (call between Backend::new_frame() and Backend::render()).
void draw_studio(GuiState& state);

}  // namespace mpc::gui
