// Log panel: engine messages (through the mpc::log sink) and the studio's own actions.
#include <imgui.h>

#include "panels.hpp"

namespace mpc::gui {

void draw_log_panel(GuiState& state, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Log", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  if (ImGui::SmallButton("Clear")) {
    state.log.clear();
    state.log_seen = 0;
  }
  ImGui::SameLine();
  ImGui::TextDisabled("%zu messages", state.log.size());
  ImGui::Separator();
  ImGui::BeginChild("##log_lines", ImVec2(0, 0), false, ImGuiWindowFlags_HorizontalScrollbar);
  for (const LogEntry& e : state.log) {
    const ImVec4 col = e.level == LogLevel::error     ? ImVec4(0.98f, 0.45f, 0.45f, 1.0f)
                       : e.level == LogLevel::warning ? ImVec4(0.98f, 0.78f, 0.38f, 1.0f)
                                                      : ImGui::GetStyle().Colors[ImGuiCol_Text];
    ImGui::TextDisabled("%6.1f", e.time);
    ImGui::SameLine();
    ImGui::PushStyleColor(ImGuiCol_Text, col);
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextUnformatted(e.text.c_str());
    ImGui::PopTextWrapPos();
    ImGui::PopStyleColor();
  }
  if (state.log_seen != state.log.size()) {  // new messages: follow them
    ImGui::SetScrollHereY(1.0f);
    state.log_seen = state.log.size();
  }
  ImGui::EndChild();
  ImGui::End();
}

}  // namespace mpc::gui
