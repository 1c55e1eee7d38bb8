// Metrics panel: the run's numbers from mpc::Metrics, and the control step at the cursor with,
// on request, its solver iterations.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "panels.hpp"

namespace mpc::gui {

namespace {

const ImVec4 kGood(0.45f, 0.85f, 0.55f, 1.0f);
const ImVec4 kBad(0.98f, 0.45f, 0.45f, 1.0f);
constexpr ImGuiTableFlags kTableFlags =
    ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerH | ImGuiTableFlags_SizingStretchProp;

void value_cell(const char* format, double v) {
  ImGui::TableNextColumn();
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  // Right-aligned numbers.
  const float w = ImGui::CalcTextSize(buf).x;
  ImGui::SetCursorPosX(ImGui::GetCursorPosX() + ImGui::GetContentRegionAvail().x - w);
  ImGui::TextUnformatted(buf);
}

void count_row(const char* label, int count, const char* detail) {
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::TextUnformatted(label);
  ImGui::TableNextColumn();
  ImGui::TextColored(count > 0 ? kBad : kGood, "%d", count);
  ImGui::TableNextColumn();
  ImGui::TextDisabled("%s", detail);
}

/// RMSE and max |e| per state.
void tracking_table(const Metrics& m) {
  ImGui::TextDisabled("Tracking (%d steps)", m.steps);
  if (!ImGui::BeginTable("tracking", 3, kTableFlags)) return;
  ImGui::TableSetupColumn("state", ImGuiTableColumnFlags_WidthStretch, 1.2f);
  ImGui::TableSetupColumn("RMSE", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableSetupColumn("max |e|", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableHeadersRow();
  for (Eigen::Index i = 0; i < m.rmse.size(); ++i) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    const auto ii = static_cast<std::size_t>(i);
    ImGui::TextUnformatted(ii < m.state_names.size() ? m.state_names[ii].c_str() : "?");
    value_cell("%.4g", m.rmse(i));
    value_cell("%.4g", i < m.max_abs_error.size() ? m.max_abs_error(i) : 0.0);
  }
  ImGui::EndTable();
}

/// Max |u| per input next to its bound (the larger magnitude of the two).
void inputs_table(const Metrics& m, const MpcProblem& p) {
  if (!ImGui::BeginTable("inputs", 3, kTableFlags)) return;
  ImGui::TableSetupColumn("input", ImGuiTableColumnFlags_WidthStretch, 1.2f);
  ImGui::TableSetupColumn("max |u|", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableSetupColumn("bound", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableHeadersRow();
  for (Eigen::Index j = 0; j < m.max_abs_u.size(); ++j) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    const auto jj = static_cast<std::size_t>(j);
    ImGui::TextUnformatted(jj < m.input_names.size() ? m.input_names[jj].c_str() : "?");
    value_cell("%.4g", m.max_abs_u(j));
    const double b =
        j < p.u_max.size() && j < p.u_min.size() ? std::max(std::abs(p.u_min(j)), std::abs(p.u_max(j))) : INFINITY;
    if (b < 1e19)
      value_cell("%.4g", b);
    else {
      ImGui::TableNextColumn();
      ImGui::TextDisabled("none");
    }
  }
  ImGui::EndTable();
}

void violations_table(const Metrics& m) {
  ImGui::TextDisabled("Constraints and failures");
  if (!ImGui::BeginTable("violations", 3, kTableFlags)) return;
  ImGui::TableSetupColumn("what", ImGuiTableColumnFlags_WidthStretch, 1.6f);
  ImGui::TableSetupColumn("steps", ImGuiTableColumnFlags_WidthStretch, 0.6f);
  ImGui::TableSetupColumn("detail", ImGuiTableColumnFlags_WidthStretch, 1.2f);
  char buf[64];
  std::snprintf(buf, sizeof buf, "max %.3g", m.max_state_violation);
  count_row("state violations", m.state_violations, m.state_violations > 0 ? buf : "");
  std::snprintf(buf, sizeof buf, "max %.3g", m.max_input_violation);
  count_row("input violations", m.input_violations, m.input_violations > 0 ? buf : "");
  count_row("fallback steps", m.fallbacks, "");
  count_row("failed solves", m.failed_solves, "");
  ImGui::EndTable();
  for (const std::string& f : m.failures) {  // why the run counts as failed (the CLI exits 3 on it)
    ImGui::PushStyleColor(ImGuiCol_Text, kBad);
    ImGui::TextWrapped("Run failed: %s", f.c_str());
    ImGui::PopStyleColor();
  }
}

/// Solve time median / p99 / max and iterations.
void solver_table(const Metrics& m, const std::string& solver) {
  ImGui::TextDisabled("Solver (%s)", solver.c_str());
  if (!ImGui::BeginTable("solver", 4, kTableFlags)) return;
  ImGui::TableSetupColumn("", ImGuiTableColumnFlags_WidthStretch, 1.3f);
  ImGui::TableSetupColumn("median", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableSetupColumn("p99", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableSetupColumn("max", ImGuiTableColumnFlags_WidthStretch, 1.0f);
  ImGui::TableHeadersRow();
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::TextUnformatted("solve [\xc2\xb5s]");
  value_cell("%.1f", m.solve_us_median);
  value_cell("%.1f", m.solve_us_p99);
  value_cell("%.1f", m.solve_us_max);
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::TextUnformatted("iterations");
  value_cell("%.0f", m.iterations_median);
  ImGui::TableNextColumn();
  ImGui::TextDisabled("-");
  value_cell("%.0f", static_cast<double>(m.iterations_max));
  ImGui::EndTable();
}

/// The traced iterations of the step at the cursor, one table row per iteration.
void draw_step_iterations(const StepIterations& it) {
  if (!it.error.empty()) {
    ImGui::TextColored(kBad, "%s", it.error.c_str());
    return;
  }
  ImGui::TextDisabled("%d iterations", it.traced.iterations);
  const IterationTable t = iteration_table(it.traced);
  const std::size_t shown_rows = std::min<std::size_t>(t.rows.size() + 1, 12);  // header included
  const float height = ImGui::GetTextLineHeightWithSpacing() * static_cast<float>(shown_rows + 1);
  if (!ImGui::BeginTable("iterations", static_cast<int>(t.header.size()), kTableFlags | ImGuiTableFlags_ScrollY,
                         ImVec2(0.0f, height))) {
    return;
  }
  ImGui::TableSetupScrollFreeze(0, 1);
  for (const std::string& h : t.header) ImGui::TableSetupColumn(h.c_str());
  ImGui::TableHeadersRow();
  for (const auto& row : t.rows) {
    ImGui::TableNextRow();
    for (const std::string& cell : row) {
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(cell.c_str());
    }
  }
  ImGui::EndTable();
}

/// The control step at the time cursor: its solve status, iterations, time and fallback, and on
/// request the solver's iterations of that step.
void cursor_step_line(GuiState& state, const Trace& tr) {
  const int k = cursor_step(state, tr);
  ImGui::Spacing();
  ImGui::TextDisabled("At the cursor: step %d, t = %.2f s", k, tr.t(k));
  const auto kk = static_cast<std::size_t>(k);
  const SolveStatus st = kk < tr.status.size() ? tr.status[kk] : SolveStatus::unsolved;
  ImGui::TextColored(is_success(st) ? kGood : kBad, "%s", to_string(st));
  ImGui::SameLine();
  ImGui::Text("%d it, %.1f \xc2\xb5s%s", k < tr.iterations.size() ? tr.iterations(k) : 0,
              k < tr.solve_us.size() ? tr.solve_us(k) : 0.0,
              kk < tr.fallback.size() && tr.fallback[kk] != 0 ? ", fallback" : "");
  // The solver's iterations of this step, replayed on request (the run must be the one shown).
  if (state.iterations.revision == state.revision && state.iterations.step == k) {
    draw_step_iterations(state.iterations);
  } else if (state.run_error.empty() && !run_pending(state) && ImGui::SmallButton("Iterations of this step")) {
    trace_step_iterations(state, k);
  }
}

}  // namespace

void draw_metrics_panel(GuiState& state, const StudioRun* run, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Metrics", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  if (run == nullptr) {
    ImGui::TextDisabled("No run yet.");
    ImGui::End();
    return;
  }
  tracking_table(run->metrics);
  ImGui::Spacing();
  inputs_table(run->metrics, run->scenario.problem);
  ImGui::Spacing();
  violations_table(run->metrics);
  ImGui::Spacing();
  solver_table(run->metrics, run->scenario.solver.name);
  if (run->trace.steps() > 0) cursor_step_line(state, run->trace);
  ImGui::End();
}

}  // namespace mpc::gui
