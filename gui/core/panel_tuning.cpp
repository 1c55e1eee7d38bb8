// Tuning panel: every knob of the session. Each widget edits a local copy and stores it
// back when it changed; the next frame re-simulates because the session differs.
//
// [SECTION] Widgets
// [SECTION] Sections
// [SECTION] Panel
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"
#include "panels.hpp"
#include "reference_edit.hpp"
#include "solver_panel_model.hpp"

namespace mpc::gui {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kWeightMin = 1e-4, kWeightMax = 1e5;
const ImVec4 kErrorColor(0.98f, 0.42f, 0.42f, 1.0f);
const ImVec4 kWarnColor(0.98f, 0.75f, 0.35f, 1.0f);
const std::vector<std::string> kNoNames;

//-----------------------------------------------------------------------------
// [SECTION] Widgets
//-----------------------------------------------------------------------------

std::string name_or_index(const std::vector<std::string>& names, int i, const char* prefix) {
  if (i < static_cast<int>(names.size())) return names[static_cast<std::size_t>(i)];
  return std::string(prefix) + std::to_string(i);
}

/// Width of the name column of a weight or bound table: the longest name, at least 82 px.
float name_column_width(const std::vector<std::string>& names, int n, const char* prefix) {
  float w = 82.0f;
  for (int i = 0; i < n; ++i) w = std::max(w, ImGui::CalcTextSize(name_or_index(names, i, prefix).c_str()).x + 6.0f);
  return std::min(w, 150.0f);
}

/// Unit of entry i ("" when unknown).
std::string unit_or_empty(const std::vector<std::string>& units, int i) {
  return i < static_cast<int>(units.size()) ? units[static_cast<std::size_t>(i)] : std::string();
}

/// Log-scale slider over a double.
bool slider_log(const char* id, double& v, double lo, double hi, const char* format = "%.5g") {
  double tmp = v;
  if (!ImGui::SliderScalar(id, ImGuiDataType_Double, &tmp, &lo, &hi, format, ImGuiSliderFlags_Logarithmic))
    return false;
  if (!std::isfinite(tmp)) return false;
  v = tmp;
  return true;
}

/// One diagonal weight: label, an on/off checkbox (off = exactly 0) and a log slider.
void weight_row(GuiState& state, const std::string& key, const std::string& label, double& w) {
  ImGui::PushID(key.c_str());
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(label.c_str());
  ImGui::TableNextColumn();
  bool on = w != 0.0;
  if (ImGui::Checkbox("##on", &on)) {
    if (on) {
      const auto it = state.parked.find(key);
      w = it != state.parked.end() ? it->second : 1.0;
    } else {
      state.parked[key] = w;
      w = 0.0;
    }
  }
  tooltip_if_hovered("Unchecked: weight exactly 0");
  ImGui::TableNextColumn();
  ImGui::SetNextItemWidth(-FLT_MIN);
  ImGui::BeginDisabled(!on);
  double shown = on ? w : state.parked.count(key) ? state.parked[key] : 1.0;
  if (slider_log("##w", shown, kWeightMin, kWeightMax) && on) w = shown;
  ImGui::EndDisabled();
  ImGui::PopID();
}

/// Diagonal of a square weight matrix (off-diagonal entries are kept as they are).
void weight_block(GuiState& state, const char* title, const char* key, Eigen::MatrixXd& M,
                  const std::vector<std::string>& names, const char* prefix) {
  const Eigen::Index n = std::min(M.rows(), M.cols());
  ImGui::TextDisabled("%s", title);
  bool off_diagonal = false;
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c)
      if (r != c && M(r, c) != 0.0) off_diagonal = true;
  if (off_diagonal) help_marker("Full matrix: only its diagonal is edited here; off-diagonal entries are kept.");
  if (!ImGui::BeginTable(key, 3, ImGuiTableFlags_SizingFixedFit)) return;
  ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed,
                          name_column_width(names, static_cast<int>(n), prefix));
  ImGui::TableSetupColumn("on", ImGuiTableColumnFlags_WidthFixed);
  ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int ii = static_cast<int>(i);
    weight_row(state, std::string(key) + "." + std::to_string(ii), name_or_index(names, ii, prefix), M(i, i));
  }
  ImGui::EndTable();
}

/// Bound pair of entry i: "bounded" checkbox and min / max drags. Empty vectors mean
/// unbounded; they are sized (with ±inf) the first time an entry gets a bound.
void bound_row(GuiState& state, const std::string& key, const std::string& label, const std::string& unit,
               std::vector<double>& lo, std::vector<double>& hi, int i, int n) {
  ImGui::PushID(key.c_str());
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(label.c_str());
  if (!unit.empty()) tooltip_if_hovered(("[" + unit + "]").c_str());
  const std::string format = unit.empty() ? std::string("%.4g") : "%.4g " + unit;
  const auto at = [i](const std::vector<double>& v, double fallback) {
    return i < static_cast<int>(v.size()) ? v[static_cast<std::size_t>(i)] : fallback;
  };
  double l = at(lo, -kInf), h = at(hi, kInf);
  const bool bounded_before = std::isfinite(l) || std::isfinite(h);
  bool bounded = bounded_before;
  ImGui::TableNextColumn();
  bool changed = false;
  if (ImGui::Checkbox("##b", &bounded)) {
    changed = true;
    if (bounded) {
      const auto pl = state.parked.find(key + ".min"), ph = state.parked.find(key + ".max");
      l = pl != state.parked.end() ? pl->second : -1.0;
      h = ph != state.parked.end() ? ph->second : 1.0;
    } else {
      state.parked[key + ".min"] = l;
      state.parked[key + ".max"] = h;
      l = -kInf;
      h = kInf;
    }
  }
  tooltip_if_hovered("Unchecked: unbounded");
  ImGui::TableNextColumn();
  if (bounded) {
    const float w = (ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemInnerSpacing.x) * 0.5f;
    const double speed =
        std::max(0.005 * std::max(std::abs(std::isfinite(l) ? l : 0.0), std::abs(std::isfinite(h) ? h : 0.0)), 1e-3);
    double tl = l, th = h;
    const double lmax = std::isfinite(h) ? h : 1e9, hmin = std::isfinite(l) ? l : -1e9;
    const double big = 1e9;
    const double neg_big = -big;
    ImGui::SetNextItemWidth(w);
    if (ImGui::DragScalar("##min", ImGuiDataType_Double, &tl, static_cast<float>(speed), &neg_big, &lmax,
                          format.c_str())) {
      l = tl;
      changed = true;
    }
    tooltip_if_hovered("lower bound");
    ImGui::SameLine(0.0f, ImGui::GetStyle().ItemInnerSpacing.x);
    ImGui::SetNextItemWidth(w);
    if (ImGui::DragScalar("##max", ImGuiDataType_Double, &th, static_cast<float>(speed), &hmin, &big, format.c_str())) {
      h = th;
      changed = true;
    }
    tooltip_if_hovered("upper bound");
  } else {
    ImGui::AlignTextToFramePadding();
    ImGui::TextDisabled("unbounded");
  }
  if (changed) {
    if (static_cast<int>(lo.size()) != n) lo.assign(static_cast<std::size_t>(n), -kInf);
    if (static_cast<int>(hi.size()) != n) hi.assign(static_cast<std::size_t>(n), kInf);
    lo[static_cast<std::size_t>(i)] = l;
    hi[static_cast<std::size_t>(i)] = h;
  }
  ImGui::PopID();
}

void bound_block(GuiState& state, const char* title, const char* key, std::vector<double>& lo, std::vector<double>& hi,
                 int n, const std::vector<std::string>& names, const std::vector<std::string>& units,
                 const char* prefix) {
  ImGui::TextDisabled("%s", title);
  if (!ImGui::BeginTable(key, 3, ImGuiTableFlags_SizingFixedFit)) return;
  ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed, name_column_width(names, n, prefix));
  ImGui::TableSetupColumn("on", ImGuiTableColumnFlags_WidthFixed);
  ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
  for (int i = 0; i < n; ++i)
    bound_row(state, std::string(key) + "." + std::to_string(i), name_or_index(names, i, prefix),
              unit_or_empty(units, i), lo, hi, i, n);
  ImGui::EndTable();
}

/// Label on the left, widget filling the rest of the row.
void label(const char* text) {
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(text);
  ImGui::SameLine(96.0f);
  ImGui::SetNextItemWidth(-FLT_MIN);
}

//-----------------------------------------------------------------------------
// [SECTION] Sections
//-----------------------------------------------------------------------------

/// Model combo (loads the model's default session) and session combo (every shipped session,
/// grouped by model).
/// The session's model (a shipped robot or the one the session writes); null when it does not build.
std::shared_ptr<const RobotModel> model_of(const Session& s) {
  try {
    return session_model(s);
  } catch (const InputError&) {
    return nullptr;
  }
}

void section_pickers(GuiState& state) {
  refresh_catalog(state);
  const Session& s = state.session;
  const std::shared_ptr<const RobotModel> model = model_of(s);
  const RobotModel* robot = model.get();
  std::string to_load;

  label("model");
  const std::string model_preview = robot != nullptr && !robot->title.empty() ? robot->title : s.model;
  if (ImGui::BeginCombo("##model", model_preview.c_str())) {
    for (const ModelGroup& g : state.catalog) {
      if (g.model.empty()) continue;
      const bool has_default = g.default_index >= 0;
      ImGui::BeginDisabled(!has_default);
      const std::string item = g.title + "##model_" + g.model;
      if (ImGui::Selectable(item.c_str(), g.model == s.model) && has_default)
        to_load = g.sessions[static_cast<std::size_t>(g.default_index)].path;
      ImGui::EndDisabled();
      const std::string tip =
          g.model + (has_default ? ": opens " + g.default_file
                                 : ": no default session shipped (" +
                                       (g.default_file.empty() ? std::string("none named")
                                                               : "sessions/" + g.default_file + " missing") +
                                       ")");
      if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("%s", tip.c_str());
    }
    ImGui::EndCombo();
  }
  tooltip_if_hovered("Robot model: choosing one opens its default session");

  label("session");
  int current_index = -1;
  const int current_group = find_group_of(state.catalog, state.session_path, &current_index);
  std::string preview = s.name.empty() ? std::string("(unnamed)") : s.name;
  if (current_group < 0 && !state.session_path.empty()) preview += "  (" + state.session_path + ")";
  if (ImGui::BeginCombo("##session", preview.c_str(), ImGuiComboFlags_HeightLarge)) {
    for (std::size_t gi = 0; gi < state.catalog.size(); ++gi) {
      const ModelGroup& g = state.catalog[gi];
      if (g.sessions.empty()) continue;
      ImGui::TextDisabled("%s", g.title.c_str());
      for (std::size_t i = 0; i < g.sessions.size(); ++i) {
        const SessionEntry& e = g.sessions[i];
        const bool selected = static_cast<int>(gi) == current_group && static_cast<int>(i) == current_index;
        const std::string item =
            "   " + e.name + (static_cast<int>(i) == g.default_index ? "  (default)" : "") + "##" + e.path;
        ImGui::BeginDisabled(!e.error.empty());
        if (ImGui::Selectable(item.c_str(), selected) && e.error.empty()) to_load = e.path;
        ImGui::EndDisabled();
        if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) {
          ImGui::BeginTooltip();
          ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.0f);
          ImGui::TextUnformatted(e.file.c_str());
          if (!e.description.empty()) ImGui::TextDisabled("%s", e.description.c_str());
          if (!e.error.empty()) ImGui::TextColored(kErrorColor, "%s", e.error.c_str());
          ImGui::PopTextWrapPos();
          ImGui::EndTooltip();
        }
      }
    }
    if (state.catalog.empty() ||
        std::all_of(state.catalog.begin(), state.catalog.end(), [](const ModelGroup& g) { return g.sessions.empty(); }))
      ImGui::TextDisabled("No sessions found%s",
                          state.sessions_dir.empty() ? "" : (" in " + state.sessions_dir).c_str());
    ImGui::Separator();
    if (ImGui::Selectable("Rescan sessions folder")) refresh_catalog(state, true);
    ImGui::EndCombo();
  }
  tooltip_if_hovered("Shipped sessions (sessions/*.yaml), grouped by model; choosing one re-simulates");
  if (!to_load.empty()) load_session_file(state, to_load);
}

void section_header(GuiState& state) {
  section_pickers(state);
  const Session& s = state.session;
  const std::shared_ptr<const RobotModel> model = model_of(s);
  const RobotModel* robot = model.get();
  ImGui::TextUnformatted(s.name.empty() ? "(unnamed session)" : s.name.c_str());
  const char* title = robot != nullptr && !robot->title.empty() ? robot->title.c_str() : s.model.c_str();
  ImGui::SameLine();
  if (ImGui::GetContentRegionAvail().x < ImGui::CalcTextSize(title).x) ImGui::NewLine();
  ImGui::TextDisabled("%s", title);
  if (!s.description.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    ImGui::TextWrapped("%s", s.description.c_str());
    ImGui::PopStyleColor();
  }
  if (!state.run_error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kErrorColor);
    ImGui::TextWrapped("%s", state.run_error.c_str());
    ImGui::PopStyleColor();
    ImGui::TextDisabled(state.run ? "Showing the last good run." : "No run yet.");
  } else if (state.run && state.run->spectral_radius >= 1.0) {
    ImGui::PushStyleColor(ImGuiCol_Text, kWarnColor);
    ImGui::TextWrapped("Unconstrained closed loop diverges (spectral radius %.4f): raise QN or N.",
                       state.run->spectral_radius);
    ImGui::PopStyleColor();
  }
  if (ImGui::Button("Revert")) state.session = state.loaded;
  tooltip_if_hovered("Back to the session as loaded");
  ImGui::SameLine();
  ImGui::AlignTextToFramePadding();
  if (run_pending(state))
    ImGui::TextColored(kWarnColor, "simulating...%s", state.run ? " (showing the last run)" : "");
  else if (state.run)
    ImGui::TextDisabled("run #%d, simulated in %.1f ms", state.revision, state.run->simulate_ms);
}

/// QN: its sliders, or (QN: dare) what it is; buttons for the usual choices.
void terminal_weight_block(GuiState& state, const std::vector<std::string>& xs) {
  ControllerConfig& c = state.session.controller;
  if (c.QN_dare) {
    ImGui::TextDisabled("QN (terminal weight)");
    ImGui::TextWrapped("DARE of the model with Q and R: the unconstrained infinite-horizon cost to go");
    if (ImGui::SmallButton("Edit QN as weights")) {
      const bool have = state.run && state.run->scenario.problem.QN.rows() == c.Q.rows();
      c.QN = have ? state.run->scenario.problem.QN : Eigen::MatrixXd(10.0 * c.Q);
      c.QN_dare = false;
    }
    tooltip_if_hovered("Start from the DARE solution of the last run");
    return;
  }
  weight_block(state, "QN (terminal weight)", "QN", c.QN, xs, "x");
  if (c.Q.rows() != c.QN.rows() || c.Q.cols() != c.QN.cols()) return;
  if (ImGui::SmallButton("QN = 10 Q")) c.QN = 10.0 * c.Q;
  tooltip_if_hovered("Terminal weight ten times the stage weight (the paper's choice)");
  ImGui::SameLine();
  if (ImGui::SmallButton("QN = Q")) c.QN = c.Q;
  ImGui::SameLine();
  if (ImGui::SmallButton("QN = DARE")) {
    c.QN_dare = true;
    c.QN.resize(0, 0);
  }
  tooltip_if_hovered(
      "The Riccati solution of the model with Q and R (QN: dare): stable at any horizon without "
      "active constraints");
}

void section_weights(GuiState& state, const RobotModel* robot) {
  if (!ImGui::CollapsingHeader("Weights", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ControllerConfig& c = state.session.controller;
  const std::vector<std::string>& xs = robot != nullptr ? robot->state_names : kNoNames;
  const std::vector<std::string>& us = robot != nullptr ? robot->input_names : kNoNames;
  weight_block(state, "Q (stage state weight)", "Q", c.Q, xs, "x");
  terminal_weight_block(state, xs);
  weight_block(state, "R (input weight)", "R", c.R, us, "u");
}

void section_timing(GuiState& state) {
  if (!ImGui::CollapsingHeader("Horizon and timing", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ControllerConfig& c = state.session.controller;
  int n = c.horizon;
  label("horizon N");
  if (ImGui::SliderInt("##N", &n, 1, 100, "%d steps", ImGuiSliderFlags_AlwaysClamp)) c.horizon = n;
  label("dt");
  slider_log("##dt", c.dt, 1e-3, 0.2, "%.4f s");
  label("duration");
  double d = state.session.simulation.duration;
  const double dmin = 0.1, dmax = 120.0;
  if (ImGui::SliderScalar("##dur", ImGuiDataType_Double, &d, &dmin, &dmax, "%.1f s", ImGuiSliderFlags_Logarithmic))
    state.session.simulation.duration = d;
  ImGui::TextDisabled("%d control steps, horizon %.3f s",
                      c.dt > 0 ? static_cast<int>(std::lround(state.session.simulation.duration / c.dt)) : 0,
                      c.horizon * c.dt);
}

void section_bounds(GuiState& state, const RobotModel* robot) {
  if (!ImGui::CollapsingHeader("Bounds", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ControllerConfig& c = state.session.controller;
  const int nx = robot != nullptr ? robot->nx() : static_cast<int>(c.Q.rows());
  const int nu = robot != nullptr ? robot->nu() : static_cast<int>(c.R.rows());
  bound_block(state, "Inputs", "input", c.input_min, c.input_max, nu, robot != nullptr ? robot->input_names : kNoNames,
              robot != nullptr ? robot->input_units : kNoNames, "u");
  bound_block(state, "States (q1..qN)", "state", c.state_min, c.state_max, nx,
              robot != nullptr ? robot->state_names : kNoNames, robot != nullptr ? robot->state_units : kNoNames, "x");
}

/// Tooltip of a setting's row: name, type, default, how to edit it, and its validate() messages.
std::string setting_tip(const SettingRow& row, bool zero_checkbox) {
  char def[48];
  switch (row.setting.type) {
    case SettingType::real:
      std::snprintf(def, sizeof def, "%.6g", row.default_value);
      break;
    case SettingType::integer:
      std::snprintf(def, sizeof def, "%.0f", row.default_value);
      break;
    case SettingType::boolean:
      std::snprintf(def, sizeof def, "%s", row.default_value != 0.0 ? "on" : "off");
      break;
  }
  static const char* const kTypes[] = {"real", "integer", "on/off"};
  std::string tip = row.setting.name + " (" + kTypes[static_cast<int>(row.setting.type)] + "), default " + def;
  if (!row.setting.description.empty()) tip += "\n" + row.setting.description;
  if (row.setting.type == SettingType::real) {
    tip += "\nSlider (log scale over positive values); Ctrl+click to type any value";
    if (zero_checkbox) tip += "\nUnchecked: exactly 0";
  } else if (row.setting.type == SettingType::integer) {
    tip += "\nAt least 0";
  }
  for (const std::string& m : row.problems) tip += "\n" + m;
  return tip;
}

/// Format of a real setting's slider. ImGui's logarithmic slider treats |v| below 10^-precision
/// of its format as zero (1.86: logarithmic_zero_epsilon), so "%.4g" would pin 1e-9 at the left
/// end; 15 digits keep 1e-15 apart and print short values as they are (0.995, 1e-09). What a
/// drag stores is rounded to kSettingDigits significant digits.
constexpr const char* kSettingFormat = "%.15g";
constexpr int kSettingDigits = 4;

/// A real setting: an "exactly 0" checkbox when 0 is its default or its value (time_limit: 0 =
/// none; the value it had is parked under `key`), then a log slider over real_setting_range.
/// The range is computed from the value the slider had when the drag started (kept in ImGui's
/// window storage while the slider is active), so it holds still under the mouse. Returns
/// true when `v` changed.
bool real_setting_widget(GuiState& state, const std::string& key, const SettingRow& row, const std::string& tip,
                         double& v) {
  bool changed = false;
  const bool zero_checkbox = row.default_value == 0.0 || v == 0.0;
  bool on = v != 0.0;
  if (zero_checkbox) {
    if (ImGui::Checkbox("##on", &on)) {
      if (on) {
        const auto it = state.parked.find(key);
        v = it != state.parked.end() && it->second != 0.0 ? it->second
            : row.default_value != 0.0                    ? row.default_value
                                                          : 1.0;
      } else {
        state.parked[key] = v;
        v = 0.0;
      }
      changed = true;
    }
    tooltip_if_hovered("Unchecked: exactly 0");
    ImGui::SameLine();
  }
  if (zero_checkbox && !on) {
    ImGui::BeginDisabled();
    const auto it = state.parked.find(key);
    double shown = it != state.parked.end() && it->second != 0.0 ? it->second : 1.0;
    const RealRange r = real_setting_range(row.default_value, shown);
    ImGui::SliderScalar("##v", ImGuiDataType_Double, &shown, &r.lo, &r.hi, "0", ImGuiSliderFlags_Logarithmic);
    ImGui::EndDisabled();
    return changed;
  }
  ImGuiStorage* storage = ImGui::GetStateStorage();
  const ImGuiID active_id = ImGui::GetID("##active"), anchor_id = ImGui::GetID("##anchor");
  const bool was_active = storage->GetBool(active_id, false);
  const double anchor = was_active ? static_cast<double>(storage->GetFloat(anchor_id, static_cast<float>(v))) : v;
  const RealRange r = real_setting_range(row.default_value, anchor);
  double tmp = v;
  const bool moved = ImGui::SliderScalar("##v", ImGuiDataType_Double, &tmp, &r.lo, &r.hi, kSettingFormat,
                                         r.logarithmic ? ImGuiSliderFlags_Logarithmic : ImGuiSliderFlags_None);
  const bool active = ImGui::IsItemActive();
  tooltip_if_hovered(tip.c_str());
  storage->SetBool(active_id, active);
  if (active && !was_active) storage->SetFloat(anchor_id, static_cast<float>(anchor));
  tmp = round_significant(tmp, kSettingDigits);
  if (moved && std::isfinite(tmp) && tmp != v) {
    v = tmp;
    changed = true;
  }
  return changed;
}

void solver_combo(SolverConfig& sc) {
  label("solver");
  if (ImGui::BeginCombo("##solver", sc.name.c_str())) {
    for (const std::string& n : solver_names()) {
      if (ImGui::Selectable(n.c_str(), n == sc.name)) sc.name = n;
      if (solver_needs_structure(n)) tooltip_if_hovered("Works on the MPC structure of the problem");
    }
    ImGui::EndCombo();
  }
  tooltip_if_hovered("QP solver of the closed loop; the rows below are its settings");
}

/// The "<solver> settings" title and its Defaults button.
void settings_title(SolverConfig& sc, const SolverPanelModel& model) {
  ImGui::AlignTextToFramePadding();
  ImGui::TextDisabled("%s settings", sc.name.c_str());
  if (!model.rows.empty()) {
    const float button_w = ImGui::CalcTextSize("Defaults").x + ImGui::GetStyle().FramePadding.x * 2.0f;
    ImGui::SameLine(std::max(ImGui::GetWindowContentRegionMax().x - button_w, ImGui::GetCursorPosX()));
    ImGui::BeginDisabled(model.all_default());
    if (ImGui::SmallButton("Defaults")) reset_solver_settings(sc);
    ImGui::EndDisabled();
    tooltip_if_hovered(("Every setting of " + sc.name + " back to its default").c_str());
  }
}

/// Messages in the error color, wrapped.
void error_lines(const std::vector<std::string>& messages) {
  if (messages.empty()) return;
  ImGui::PushStyleColor(ImGuiCol_Text, kErrorColor);
  for (const std::string& m : messages) ImGui::TextWrapped("%s", m.c_str());
  ImGui::PopStyleColor();
}

/// The widget of one setting by its type; returns true when `v` changed.
bool setting_widget(GuiState& state, const SolverConfig& sc, const SettingRow& row, const std::string& tip, double& v) {
  switch (row.setting.type) {
    case SettingType::real:
      return real_setting_widget(state, "solver." + sc.name + "." + row.setting.name, row, tip, v);
    case SettingType::integer: {
      // A typed number applies on Enter (typing 4000 would otherwise re-run the loop with 4,
      // 40 and 400 on the way); the - and + buttons apply at once.
      int i = static_cast<int>(v);
      const bool entered = ImGui::InputInt("##v", &i, 1, 10, ImGuiInputTextFlags_EnterReturnsTrue);
      if (entered) v = std::max(i, 0);
      tooltip_if_hovered((tip + "\nType a value and press Enter; - and + apply at once.").c_str());
      return entered;
    }
    case SettingType::boolean: {
      bool b = v != 0.0;
      const bool clicked = ImGui::Checkbox("##v", &b);
      if (clicked) v = b ? 1.0 : 0.0;
      tooltip_if_hovered(tip.c_str());
      return clicked;
    }
  }
  return false;
}

/// One setting: its name (red with problems, highlighted off its default), its widget, a reset
/// button off the default, and the messages validate() gives for it.
void setting_row(GuiState& state, SolverConfig& sc, const SettingRow& row, float name_w) {
  const std::string& name = row.setting.name;
  ImGui::PushID(name.c_str());
  const bool zero_checkbox =
      row.setting.type == SettingType::real && (row.default_value == 0.0 || row.setting.value == 0.0);
  const std::string tip = setting_tip(row, zero_checkbox);
  ImGui::AlignTextToFramePadding();
  if (!row.problems.empty())
    ImGui::TextColored(kErrorColor, "%s", name.c_str());
  else if (!row.is_default())
    ImGui::TextColored(kWarnColor, "%s", name.c_str());
  else
    ImGui::TextUnformatted(name.c_str());
  tooltip_if_hovered(tip.c_str());
  ImGui::SameLine(name_w);
  const ImGuiStyle& style = ImGui::GetStyle();
  const float reset_w =
      row.is_default() ? 0.0f : ImGui::CalcTextSize("x").x + style.FramePadding.x * 2 + style.ItemSpacing.x;
  ImGui::BeginGroup();
  ImGui::PushItemWidth(-FLT_MIN - reset_w);
  double v = row.setting.value;
  const bool changed = setting_widget(state, sc, row, tip, v);
  ImGui::PopItemWidth();
  ImGui::EndGroup();
  if (changed) apply_solver_setting(sc, name, v);
  if (!row.is_default()) {
    ImGui::SameLine();
    if (ImGui::SmallButton("x")) apply_solver_setting(sc, name, row.default_value);
    tooltip_if_hovered("Back to the default");
  }
  error_lines(row.problems);
  ImGui::PopID();
}

/// The selected solver and its settings, row by row from the engine's table
/// (mpc::solver_settings): reals on a log slider, integers in a field (at least 0), on/off
/// settings as checkboxes. Rows off their default are highlighted with a reset button; the
/// messages SolverConfig::validate() gives for a setting are shown under its row.
void section_solver(GuiState& state) {
  if (!ImGui::CollapsingHeader("Solver", ImGuiTreeNodeFlags_DefaultOpen)) return;
  SolverConfig& sc = state.session.controller.solver;
  solver_combo(sc);
  const SolverPanelModel model = solver_panel_model(sc);
  settings_title(sc, model);

  float name_w = 96.0f;
  for (const SettingRow& row : model.rows)
    name_w = std::max(name_w, ImGui::CalcTextSize(row.setting.name.c_str()).x + 14.0f);
  name_w = std::min(name_w, 170.0f);
  for (const SettingRow& row : model.rows) setting_row(state, sc, row, name_w);
  error_lines(model.other_problems);
  if (!model.valid()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    ImGui::TextWrapped("The solver rejects these settings; the plots show the last good run.");
    ImGui::PopStyleColor();
  }
}

/// Combo over the model's state names; returns true when `value` changed.
bool state_combo(const char* id, std::string& value, const std::vector<std::string>& names) {
  bool changed = false;
  if (ImGui::BeginCombo(id, value.empty() ? "(none)" : value.c_str())) {
    for (const std::string& n : names)
      if (ImGui::Selectable(n.c_str(), n == value)) {
        changed = n != value;
        value = n;
      }
    ImGui::EndCombo();
  }
  return changed;
}

/// The kind combo (switching keeps what fits the new kind) with the kind's summary.
void reference_kind_combo(GuiState& state, ReferenceConfig& r, const std::vector<std::string>& names, int nu) {
  label("kind");
  if (ImGui::BeginCombo("##ref_kind", r.kind.c_str())) {
    for (const std::string& k : reference_kinds())
      if (ImGui::Selectable(k.c_str(), k == r.kind) && k != r.kind)
        r = switch_reference_kind(r, k, names, nu, state.session.source_dir);
    ImGui::EndCombo();
  }
  tooltip_if_hovered("Reference kind (kinds and parameters as the engine defines them)");
}

/// The driven state, states or file, as far as the kind reads them (or the session sets them).
void reference_driven(ReferenceConfig& r, const ReferenceKindUi& info, const std::vector<std::string>& names) {
  if (info.uses_state || !r.state.empty()) {
    label("state");
    state_combo("##ref_state", r.state, names);
    tooltip_if_hovered("The state the signal drives; the others follow the base values");
  }
  if (info.uses_states || !r.states.empty()) {
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("states");
    tooltip_if_hovered(("The states the path drives, in the kind's axis order: " + info.drives).c_str());
    for (std::size_t i = 0; i < r.states.size(); ++i) {
      ImGui::PushID(static_cast<int>(i));
      ImGui::SameLine();
      ImGui::SetNextItemWidth(std::max(60.0f, ImGui::CalcTextSize(r.states[i].c_str()).x + 34.0f));
      state_combo("##ref_states", r.states[i], names);
      ImGui::PopID();
    }
  }
  if (info.uses_file || !r.file.empty()) {
    label("file");
    char buf[512];
    std::snprintf(buf, sizeof buf, "%s", r.file.c_str());
    if (ImGui::InputText("##ref_file", buf, sizeof buf, ImGuiInputTextFlags_EnterReturnsTrue)) r.file = buf;
    tooltip_if_hovered(
        "CSV file: time column first, then one column per driven state (relative to the session file); Enter applies");
  }
}

/// One parameter: an on/off checkbox unless required (off = the kind's default; the value is
/// parked), and a drag over its value.
void reference_param_row(GuiState& state, ReferenceConfig& r, const ReferenceParamInfo& p) {
  const std::string& key = p.name;
  ImGui::PushID(key.c_str());
  const auto it = r.params.find(key);
  bool set = it != r.params.end();
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(key.c_str());
  const std::string tip =
      p.description + (p.unit.empty() ? "" : " [" + p.unit + "]") + (p.required ? " (required)" : "");
  tooltip_if_hovered(tip.c_str());
  ImGui::SameLine(96.0f);
  if (!p.required) {
    if (ImGui::Checkbox("##set", &set)) {
      if (set) {
        const auto pk = state.parked.find("ref." + key);
        r.params[key] = pk != state.parked.end() ? pk->second : 1.0;
      } else {
        state.parked["ref." + key] = it->second;
        r.params.erase(key);
      }
    }
    tooltip_if_hovered("Unchecked: the kind's default");
    ImGui::SameLine();
  }
  ImGui::SetNextItemWidth(-FLT_MIN);
  const auto cur = r.params.find(key);
  if (cur != r.params.end()) {
    double v = cur->second;
    const std::string format = p.unit.empty() ? std::string("%.4g") : "%.4g " + p.unit;
    if (ImGui::DragScalar("##v", ImGuiDataType_Double, &v, static_cast<float>(std::max(std::abs(v) * 0.005, 1e-3)),
                          nullptr, nullptr, format.c_str()) &&
        std::isfinite(v))
      cur->second = v;
    tooltip_if_hovered(tip.c_str());
  } else {
    ImGui::AlignTextToFramePadding();
    ImGui::TextDisabled("default");
  }
  ImGui::PopID();
}

/// The base values of the states the reference does not drive.
void reference_base(ReferenceConfig& r, const RobotModel* robot, const std::vector<std::string>& names) {
  if (names.empty() || !ImGui::TreeNode("Base values (states not driven)")) return;
  if (ImGui::BeginTable("##ref_base", 2, ImGuiTableFlags_SizingFixedFit)) {
    ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed,
                            name_column_width(names, static_cast<int>(names.size()), "x"));
    ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
    for (std::size_t i = 0; i < names.size(); ++i) {
      ImGui::PushID(static_cast<int>(i));
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::AlignTextToFramePadding();
      ImGui::TextUnformatted(names[i].c_str());
      ImGui::TableNextColumn();
      double v = i < r.base.size() ? r.base[i] : 0.0;
      const std::string unit =
          robot != nullptr ? unit_or_empty(robot->state_units, static_cast<int>(i)) : std::string();
      const std::string format = unit.empty() ? std::string("%.4g") : "%.4g " + unit;
      ImGui::SetNextItemWidth(-FLT_MIN);
      if (ImGui::DragScalar("##b", ImGuiDataType_Double, &v, 0.005f, nullptr, nullptr, format.c_str()) &&
          std::isfinite(v)) {
        if (r.base.size() != names.size()) r.base.resize(names.size(), 0.0);
        r.base[i] = v;
      }
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  ImGui::TreePop();
}

void section_reference(GuiState& state, const RobotModel* robot) {
  if (!ImGui::CollapsingHeader("Reference", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ReferenceConfig& r = state.session.reference;
  const std::vector<std::string>& names = robot != nullptr ? robot->state_names : kNoNames;
  reference_kind_combo(state, r, names, robot != nullptr ? robot->nu() : 0);
  const ReferenceKindUi info = reference_kind_ui(r.kind);
  if (!info.summary.empty()) {
    ImGui::SameLine();
    ImGui::TextDisabled("(?)");
    tooltip_if_hovered((info.summary + (info.drives.empty() ? "" : "\nDrives: " + info.drives)).c_str());
  }
  reference_driven(r, info, names);

  // Parameters the kind takes (mpc::reference_kind_info()) and any others the session sets.
  std::vector<ReferenceParamInfo> params = info.params;
  for (const auto& kv : r.params)
    if (std::none_of(params.begin(), params.end(), [&](const ReferenceParamInfo& p) { return p.name == kv.first; }))
      params.push_back({kv.first, "", false, "not a parameter of this kind"});
  for (const ReferenceParamInfo& p : params) reference_param_row(state, r, p);
  reference_base(r, robot, names);
}

void section_simulation(GuiState& state) {
  if (!ImGui::CollapsingHeader("Simulation", ImGuiTreeNodeFlags_DefaultOpen)) return;
  SimulationConfig& s = state.session.simulation;
  label("plant");
  if (ImGui::BeginCombo("##plant", s.plant.c_str())) {
    for (const char* p : {"linear", "nonlinear"})
      if (ImGui::Selectable(p, s.plant == p)) s.plant = p;
    ImGui::EndCombo();
  }
  tooltip_if_hovered("linear: the discrete model the MPC plans on; nonlinear: the model's dynamics (RK4)");
  if (s.plant == "nonlinear") {
    label("RK4 substeps");
    int n = s.substeps;
    if (ImGui::SliderInt("##substeps", &n, 1, 100, "%d per period", ImGuiSliderFlags_AlwaysClamp)) s.substeps = n;
    const bool hierarchical = state.run && state.run->scenario.plant && state.run->scenario.plant->inner_period() > 0.0;
    if (hierarchical) {
      label("inner loop");
      ImGui::Checkbox("##inner", &s.inner_loop);
      tooltip_if_hovered(
          "Checked: the inner loop runs as a discrete controller at its own rate with the MPC's command "
          "held (the real robot); unchecked: the ideal continuous inner loop");
    }
  }
}

void section_model(GuiState& state, const RobotModel* robot) {
  if (robot == nullptr) return;
  if (!ImGui::CollapsingHeader("Model parameters")) return;
  ImGui::TextDisabled("Edits become model.parameters overrides");
  const ModelParameters defaults = robot->default_parameters();
  float name_w = 96.0f;
  for (const Parameter& p : defaults.items()) name_w = std::max(name_w, ImGui::CalcTextSize(p.name.c_str()).x + 8.0f);
  name_w = std::min(name_w, 170.0f);
  for (const Parameter& p : defaults.items()) {
    ImGui::PushID(p.name.c_str());
    const auto it = state.session.parameters.find(p.name);
    const bool overridden = it != state.session.parameters.end();
    double v = overridden ? it->second : p.value;
    ImGui::AlignTextToFramePadding();
    if (overridden)
      ImGui::TextColored(kWarnColor, "%s", p.name.c_str());
    else
      ImGui::TextUnformatted(p.name.c_str());
    char def[48];
    std::snprintf(def, sizeof def, "%.6g", p.value);
    const std::string tip = p.description + (p.unit.empty() ? "" : " [" + p.unit + "]") +
                            (p.source.empty() ? "" : "\nSource: " + p.source) +
                            (overridden ? "\nDefault: " + std::string(def) : "");
    tooltip_if_hovered(tip.c_str());
    ImGui::SameLine(name_w);
    const float reset_w = overridden ? ImGui::CalcTextSize("x").x + ImGui::GetStyle().FramePadding.x * 2 + 4.0f : 0.0f;
    ImGui::SetNextItemWidth(-FLT_MIN - reset_w);
    const std::string format = p.unit.empty() ? "%.4g" : "%.4g " + p.unit;
    if (ImGui::DragScalar("##par", ImGuiDataType_Double, &v, static_cast<float>(std::max(std::abs(v) * 0.005, 1e-5)),
                          nullptr, nullptr, format.c_str()) &&
        std::isfinite(v))
      state.session.parameters[p.name] = v;
    tooltip_if_hovered(tip.c_str());
    if (overridden) {
      ImGui::SameLine();
      if (ImGui::SmallButton("x")) state.session.parameters.erase(p.name);
      tooltip_if_hovered("Back to the model's default");
    }
    ImGui::PopID();
  }
}

}  // namespace

//-----------------------------------------------------------------------------
// [SECTION] Panel
//-----------------------------------------------------------------------------

void draw_tuning_panel(GuiState& state, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Tuning", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  const std::shared_ptr<const RobotModel> model = model_of(state.session);
  const RobotModel* robot = model.get();
  section_header(state);
  ImGui::Spacing();
  section_user_model(state, robot);
  section_weights(state, robot);
  section_timing(state);
  section_bounds(state, robot);
  section_solver(state);
  section_reference(state, robot);
  section_simulation(state);
  section_model(state, robot);
  ImGui::End();
}

}  // namespace mpc::gui
