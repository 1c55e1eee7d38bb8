#pragma once
// One function per panel (each in its own panel_*.cpp). Panels read the run and edit
// GuiState; they never run the engine (draw_studio does that before drawing).
#include <imgui.h>

#include "gui_state.hpp"

namespace mpc::gui {

/// Screen rectangle a panel window occupies in the docked layout.
struct PanelRect {
  ImVec2 pos, size;
};

/// Flags shared by the docked panel windows (fixed position and size, no collapsing).
inline constexpr ImGuiWindowFlags kPanelFlags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                                ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoBringToFrontOnFocus |
                                                ImGuiWindowFlags_NoSavedSettings;

/// Places the next window at `r` (every frame: the layout follows the display size).
void place_panel(const PanelRect& r);

/// Menu bar across the top; returns its height [px].
float draw_main_menu(GuiState& state);
/// Session header, weights, horizon and timing, bounds, solver, reference, simulation.
void draw_tuning_panel(GuiState& state, const PanelRect& rect);
/// The tuning panel's section for a model the session writes (matrices or equations, editable,
/// with the model's diagnostics); nothing for a shipped robot. `robot` gives names (may be null).
void section_user_model(GuiState& state, const RobotModel* robot);
/// Store, save-as and export buttons with their paths.
void draw_files_panel(GuiState& state, const PanelRect& rect);
/// Cursor controls and the stacked state/input plots of the run.
void draw_plots_panel(GuiState& state, const StudioRun* run, const PanelRect& rect);
/// The stacked plots alone (also used for plots-only renders). `robot` supplies units (may be null).
void draw_plot_stack(GuiState& state, const Trace& trace, const MpcProblem& problem, const RobotModel* robot);
/// Tracking, constraint and solver numbers from mpc::Metrics, and the step at the cursor.
void draw_metrics_panel(GuiState& state, const StudioRun* run, const PanelRect& rect);
/// Side view of the robot at the cursor time.
void draw_robot_panel(GuiState& state, const StudioRun* run, const PanelRect& rect);
/// Messages from the engine and from the studio's own actions.
void draw_log_panel(GuiState& state, const PanelRect& rect);

/// Actions shared by the menu and the files panel; each reports to the log and status line.
void action_save_to_store(GuiState& state);
void action_save_session(GuiState& state);
void action_export(GuiState& state);

/// Small helpers.
void help_marker(const char* text);
void tooltip_if_hovered(const char* text);

}  // namespace mpc::gui
