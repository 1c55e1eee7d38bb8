// The studio frame: prepare, lay out, draw.
//
// [SECTION] Helpers
// [SECTION] Layout
// [SECTION] Main menu
// [SECTION] Frame
#include "app.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "mpc/session/session_template.hpp"
#include "panels.hpp"

namespace mpc::gui {

//-----------------------------------------------------------------------------
// [SECTION] Helpers
//-----------------------------------------------------------------------------

void place_panel(const PanelRect& r) {
  ImGui::SetNextWindowPos(r.pos, ImGuiCond_Always);
  ImGui::SetNextWindowSize(r.size, ImGuiCond_Always);
}

void help_marker(const char* text) {
  ImGui::SameLine();
  ImGui::TextDisabled("(?)");
  tooltip_if_hovered(text);
}

void tooltip_if_hovered(const char* text) {
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.0f);
    ImGui::TextUnformatted(text);
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

//-----------------------------------------------------------------------------
// [SECTION] Layout
//-----------------------------------------------------------------------------

StudioLayout studio_layout(const ImVec2& display, float top, const ViewFlags& v) {
  StudioLayout l;
  const float w = display.x, h = std::max(display.y - top, 100.0f);
  const float left = v.tuning ? std::clamp(w * 0.235f, 320.0f, 430.0f) : 0.0f;
  const bool any_right = v.metrics || v.robot || v.log;
  const float right = any_right ? std::clamp(w * 0.225f, 300.0f, 400.0f) : 0.0f;
  const float files_h = std::min(236.0f, h * 0.4f);
  l.tuning = {ImVec2(0, top), ImVec2(left, h - files_h)};
  l.files = {ImVec2(0, top + h - files_h), ImVec2(left, files_h)};
  l.plots = {ImVec2(left, top), ImVec2(std::max(w - left - right, 100.0f), h)};
  // Right column: metrics get the height their tables need, robot and log share the rest.
  const bool below = v.robot || v.log;
  const float metrics_h = v.metrics ? (below ? std::min(452.0f, h * 0.5f) : h) : 0.0f;
  const float rest = h - metrics_h;
  const float robot_h = v.robot ? (v.log ? rest * 0.64f : rest) : 0.0f;
  float y = top;
  const float x = w - right;
  l.metrics = {ImVec2(x, y), ImVec2(right, metrics_h)};
  y += metrics_h;
  l.robot = {ImVec2(x, y), ImVec2(right, robot_h)};
  y += robot_h;
  l.log = {ImVec2(x, y), ImVec2(right, top + h - y)};
  return l;
}

namespace {

void advance_cursor(GuiState& state) {
  if (!state.run) return;
  const Trace& tr = state.run->trace;
  if (tr.steps() == 0) return;
  const double t0 = tr.t(0), t1 = tr.t(tr.steps() - 1);
  if (state.cursor_time < 0.0 || !std::isfinite(state.cursor_time)) state.cursor_time = 0.5 * (t0 + t1);
  if (state.playing) {
    state.cursor_time += ImGui::GetIO().DeltaTime * state.play_speed;
    if (state.cursor_time > t1) state.cursor_time = t0;
  }
  state.cursor_time = std::clamp(state.cursor_time, t0, t1);
}

}  // namespace

//-----------------------------------------------------------------------------
// [SECTION] Main menu
//-----------------------------------------------------------------------------

namespace {

/// File > New model: a template session (as `mpcstudio-headless new`) opened unsaved.
void new_model_menu(GuiState& state) {
  if (!ImGui::BeginMenu("New model")) return;
  ImGui::SetNextItemWidth(90.0f);
  ImGui::InputInt("states", &state.new_model_states);
  ImGui::SetNextItemWidth(90.0f);
  ImGui::InputInt("inputs", &state.new_model_inputs);
  state.new_model_states = std::clamp(state.new_model_states, 1, kTemplateMaxSize);
  state.new_model_inputs = std::clamp(state.new_model_inputs, 1, kTemplateMaxSize);
  const auto open = [&](TemplateKind kind, const char* what) {
    try {
      const Session s =
          parse_session(session_template(kind, state.new_model_states, state.new_model_inputs), "new_robot.yaml");
      init_gui_state(state, s, "");
      state.status = std::string("New ") + what + " model: edit it, then File > Save session as";
      state.status_error = false;
      add_log(state, LogLevel::info, state.status);
    } catch (const std::exception& e) {
      state.status = std::string("New model failed: ") + e.what();
      state.status_error = true;
      add_log(state, LogLevel::error, state.status);
    }
  };
  if (ImGui::MenuItem("Linear (matrices)")) open(TemplateKind::linear, "linear");
  if (ImGui::MenuItem("Nonlinear (equations)")) open(TemplateKind::nonlinear, "nonlinear");
  ImGui::EndMenu();
}

}  // namespace

float draw_main_menu(GuiState& state) {
  float height = 0.0f;
  if (!ImGui::BeginMainMenuBar()) return height;
  height = ImGui::GetWindowSize().y;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::BeginMenu("Open session")) {
      refresh_catalog(state);
      std::string to_load;
      for (const ModelGroup& g : state.catalog) {
        if (g.sessions.empty()) continue;
        if (ImGui::BeginMenu(g.title.c_str())) {
          for (const SessionEntry& e : g.sessions) {
            if (ImGui::MenuItem((e.name + "##" + e.path).c_str(), e.file.c_str(), e.path == state.session_path,
                                e.error.empty()))
              to_load = e.path;
            if (!e.error.empty() && ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
              ImGui::SetTooltip("%s", e.error.c_str());
          }
          ImGui::EndMenu();
        }
      }
      ImGui::Separator();
      if (ImGui::MenuItem("Rescan sessions folder")) refresh_catalog(state, true);
      ImGui::EndMenu();
      if (!to_load.empty()) load_session_file(state, to_load);
    }
    new_model_menu(state);
    ImGui::Separator();
    if (ImGui::MenuItem("Save to store")) action_save_to_store(state);
    if (ImGui::MenuItem("Save session as")) action_save_session(state);
    if (ImGui::MenuItem("Export controller")) action_export(state);
    ImGui::Separator();
    if (ImGui::MenuItem("Revert all edits")) state.session = state.loaded;
    ImGui::Separator();
    if (ImGui::MenuItem("Quit")) state.quit_requested = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    ImGui::MenuItem("Tuning", nullptr, &state.view.tuning);
    ImGui::MenuItem("Metrics", nullptr, &state.view.metrics);
    ImGui::MenuItem("Robot", nullptr, &state.view.robot);
    ImGui::MenuItem("Log", nullptr, &state.view.log);
    ImGui::Separator();
    ImGui::MenuItem("Prediction at cursor", nullptr, &state.view.prediction);
    ImGui::MenuItem("Reference", nullptr, &state.view.reference);
    ImGui::MenuItem("Bounds", nullptr, &state.view.bounds);
    ImGui::MenuItem("Estimate (x_hat)", nullptr, &state.view.estimate);
    ImGui::EndMenu();
  }
  // Right side: what is loaded and how the last run went.
  char buf[256];
  const char* pending = run_pending(state) ? "simulating...   |   " : "";
  if (state.run) {
    std::snprintf(buf, sizeof buf, "%s%s   |   run #%d   %.1f ms", pending, state.session.name.c_str(), state.revision,
                  state.run->simulate_ms);
  } else {
    std::snprintf(buf, sizeof buf, "%s%s   |   no run", pending, state.session.name.c_str());
  }
  const float w = ImGui::CalcTextSize(buf).x;
  ImGui::SameLine(ImGui::GetWindowWidth() - w - 16.0f);
  ImGui::TextDisabled("%s", buf);
  ImGui::EndMainMenuBar();
  return height;
}

//-----------------------------------------------------------------------------
// [SECTION] Frame
//-----------------------------------------------------------------------------

void draw_studio(GuiState& state) {
  ImGuiIO& io = ImGui::GetIO();
  ++state.frame;
  state.time += io.DeltaTime;

  // Prepare: the engine runs here, before anything is drawn; panels only read the run.
  refresh_run(state);
  drain_log_inbox(state);
  advance_cursor(state);
  const std::shared_ptr<const StudioRun> run = state.run;  // keeps this frame's run alive

  const float top = draw_main_menu(state);
  const StudioLayout l = studio_layout(io.DisplaySize, top, state.view);
  if (state.view.tuning) {
    draw_tuning_panel(state, l.tuning);
    draw_files_panel(state, l.files);
  }
  draw_plots_panel(state, run.get(), l.plots);
  if (state.view.metrics) draw_metrics_panel(state, run.get(), l.metrics);
  if (state.view.robot) draw_robot_panel(state, run.get(), l.robot);
  if (state.view.log) draw_log_panel(state, l.log);
}

}  // namespace mpc::gui
