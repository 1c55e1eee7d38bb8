// Files panel: save a revision and run to the session store, save the session as YAML,
// export the controller. Results go to the log and the status line.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/io/export.hpp"
#include "mpc/session/store.hpp"
#include "panels.hpp"

namespace mpc::gui {

namespace {

constexpr std::chrono::milliseconds kGuiStoreBusyWait{5000};

void report(GuiState& state, bool ok, const std::string& text) {
  state.status = text;
  state.status_error = !ok;
  add_log(state, ok ? LogLevel::info : LogLevel::error, text);
}

/// The run of the session as edited now, or null (with a message) when it is invalid.
const StudioRun* current_run(GuiState& state, const char* action) {
  refresh_run(state);
  if (!state.run_error.empty()) {
    report(state, false, std::string(action) + ": the edited session is invalid: " + state.run_error);
    return nullptr;
  }
  if (!state.run) {
    report(state, false, std::string(action) + ": no run");
    return nullptr;
  }
  return state.run.get();
}

const char* extension_for(int format) {
  switch (format) {
    case 1:
      return ".h";
    case 2:
      return ".json";
    default:
      return ".yaml";
  }
}

}  // namespace

void action_save_to_store(GuiState& state) {
  const StudioRun* run = current_run(state, "Save to store");
  if (run == nullptr) return;
  try {
    // The window does not respond while a busy store is waited for: wait less than the command
    // line does; saving again retries.
    SessionStore store(state.store_path, StoreAccess::read_write, kGuiStoreBusyWait);
    const std::string name = state.session.name.empty() ? std::string("session") : state.session.name;
    std::ostringstream csv;
    run->trace.write_csv(csv);
    const SavedRun saved = store.save_run(name, session_to_yaml(state.session), state.store_note,
                                          metrics_to_json(run->metrics), csv.str());
    report(state, true,
           "Saved revision " + std::to_string(saved.revision) + " and run " + std::to_string(saved.run) + " of '" +
               name + "' to " + state.store_path);
  } catch (const std::exception& e) {
    report(state, false, std::string("Save to store failed: ") + e.what());
  }
}

void action_save_session(GuiState& state) {
  try {
    validate_session(state.session);
    save_session(state.session, state.save_path);
    report(state, true, "Saved session to " + state.save_path);
  } catch (const std::exception& e) {
    report(state, false, std::string("Save session failed: ") + e.what());
  }
}

void action_export(GuiState& state) {
  const StudioRun* run = current_run(state, "Export");
  if (run == nullptr) return;
  try {
    const std::vector<std::string>& names = export_format_names();
    const std::string& fmt =
        names[static_cast<std::size_t>(std::clamp(state.export_format, 0, static_cast<int>(names.size()) - 1))];
    write_file_atomic(state.export_path, export_controller(run->scenario, parse_export_format(fmt)));
    report(state, true, "Exported " + fmt + " to " + state.export_path);
  } catch (const std::exception& e) {
    report(state, false, std::string("Export failed: ") + e.what());
  }
}

void draw_files_panel(GuiState& state, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Session files", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  const float button_w = 124.0f;
  const auto row = [&](const char* id, std::string* path, const char* hint) {
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - button_w - ImGui::GetStyle().ItemSpacing.x);
    ImGui::InputTextWithHint(id, hint, path);
    ImGui::SameLine();
  };
  row("##store", &state.store_path, "store file");
  if (ImGui::Button("Save to store", ImVec2(button_w, 0))) action_save_to_store(state);
  tooltip_if_hovered("Records this parameter revision and its run in the SQLite session store");
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - button_w - ImGui::GetStyle().ItemSpacing.x);
  ImGui::InputTextWithHint("##note", "revision note (optional)", &state.store_note);

  row("##save", &state.save_path, "session.yaml");
  if (ImGui::Button("Save session as...", ImVec2(button_w, 0))) action_save_session(state);

  row("##export", &state.export_path, "controller file");
  if (ImGui::Button("Export", ImVec2(button_w, 0))) action_export(state);
  tooltip_if_hovered("Discretized model, weights, bounds and horizon for the robot");
  const std::vector<std::string>& names = export_format_names();
  ImGui::AlignTextToFramePadding();
  ImGui::TextDisabled("format");
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    ImGui::SameLine();
    if (ImGui::RadioButton(names[static_cast<std::size_t>(i)].c_str(), state.export_format == i) &&
        state.export_format != i) {
      state.export_format = i;
      if (!state.export_path.empty())
        state.export_path = std::filesystem::path(state.export_path).replace_extension(extension_for(i)).string();
    }
  }

  if (!state.status.empty()) {
    ImGui::Spacing();
    ImGui::PushStyleColor(ImGuiCol_Text,
                          state.status_error ? ImVec4(0.98f, 0.45f, 0.45f, 1.0f) : ImVec4(0.45f, 0.85f, 0.55f, 1.0f));
    ImGui::TextWrapped("%s", state.status.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::End();
}

}  // namespace mpc::gui
