// Tuning panel: every knob of the session. Each widget edits a local copy and stores it
// back when it changed; the next frame re-simulates because the session differs.
//
// [SECTION] Widgets
// [SECTION] Sections
// [SECTION] Panel
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "mpc/robot_model.hpp"
#include "panels.hpp"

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
  ImGui::TextDisabled("%s", title);
  bool off_diagonal = false;
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c)
      if (r != c && M(r, c) != 0.0) off_diagonal = true;
  if (off_diagonal) help_marker("Full matrix: only its diagonal is edited here; off-diagonal entries are kept.");
  if (!ImGui::BeginTable(key, 3, ImGuiTableFlags_SizingFixedFit)) return;
  ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed, 82.0f);
  ImGui::TableSetupColumn("on", ImGuiTableColumnFlags_WidthFixed);
  ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
  const Eigen::Index n = std::min(M.rows(), M.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    const int ii = static_cast<int>(i);
    weight_row(state, std::string(key) + "." + std::to_string(ii), name_or_index(names, ii, prefix), M(i, i));
  }
  ImGui::EndTable();
}

/// Bound pair of entry i: "bounded" checkbox and min / max drags. Empty vectors mean
/// unbounded; they are sized (with ±inf) the first time an entry gets a bound.
void bound_row(GuiState& state, const std::string& key, const std::string& label, std::vector<double>& lo,
               std::vector<double>& hi, int i, int n) {
  ImGui::PushID(key.c_str());
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(label.c_str());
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
    const double speed = std::max(0.005 * std::max(std::abs(std::isfinite(l) ? l : 0.0), std::abs(std::isfinite(h) ? h : 0.0)), 1e-3);
    double tl = l, th = h;
    const double lmax = std::isfinite(h) ? h : 1e9, hmin = std::isfinite(l) ? l : -1e9;
    const double big = 1e9;
    const double neg_big = -big;
    ImGui::SetNextItemWidth(w);
    if (ImGui::DragScalar("##min", ImGuiDataType_Double, &tl, static_cast<float>(speed), &neg_big, &lmax, "%.4g")) {
      l = tl;
      changed = true;
    }
    tooltip_if_hovered("lower bound");
    ImGui::SameLine(0.0f, ImGui::GetStyle().ItemInnerSpacing.x);
    ImGui::SetNextItemWidth(w);
    if (ImGui::DragScalar("##max", ImGuiDataType_Double, &th, static_cast<float>(speed), &hmin, &big, "%.4g")) {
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

void bound_block(GuiState& state, const char* title, const char* key, std::vector<double>& lo,
                 std::vector<double>& hi, int n, const std::vector<std::string>& names, const char* prefix) {
  ImGui::TextDisabled("%s", title);
  if (!ImGui::BeginTable(key, 3, ImGuiTableFlags_SizingFixedFit)) return;
  ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed, 82.0f);
  ImGui::TableSetupColumn("on", ImGuiTableColumnFlags_WidthFixed);
  ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
  for (int i = 0; i < n; ++i)
    bound_row(state, std::string(key) + "." + std::to_string(i), name_or_index(names, i, prefix), lo, hi, i, n);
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

void section_header(GuiState& state) {
  const Session& s = state.session;
  const RobotModel* robot = ModelRegistry::builtin().find(s.model);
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
  if (state.run) {
    ImGui::SameLine();
    ImGui::AlignTextToFramePadding();
    ImGui::TextDisabled("run #%d, simulated in %.1f ms", state.revision, state.run->simulate_ms);
  }
}

void section_weights(GuiState& state, const RobotModel* robot) {
  if (!ImGui::CollapsingHeader("Weights", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ControllerConfig& c = state.session.controller;
  const std::vector<std::string>& xs = robot != nullptr ? robot->state_names : kNoNames;
  const std::vector<std::string>& us = robot != nullptr ? robot->input_names : kNoNames;
  weight_block(state, "Q (stage state weight)", "Q", c.Q, xs, "x");
  weight_block(state, "QN (terminal weight)", "QN", c.QN, xs, "x");
  if (c.Q.rows() == c.QN.rows() && c.Q.cols() == c.QN.cols()) {
    if (ImGui::SmallButton("QN = 10 Q")) c.QN = 10.0 * c.Q;
    tooltip_if_hovered("Terminal weight ten times the stage weight (the paper's choice)");
    ImGui::SameLine();
    if (ImGui::SmallButton("QN = Q")) c.QN = c.Q;
  }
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
  bound_block(state, "Inputs", "input", c.input_min, c.input_max, nu,
              robot != nullptr ? robot->input_names : kNoNames, "u");
  bound_block(state, "States (q1..qN)", "state", c.state_min, c.state_max, nx,
              robot != nullptr ? robot->state_names : kNoNames, "x");
}

void section_solver(GuiState& state) {
  if (!ImGui::CollapsingHeader("Solver", ImGuiTreeNodeFlags_DefaultOpen)) return;
  SolverConfig& sc = state.session.controller.solver;
  const std::vector<std::string> names = solver_names();
  label("solver");
  if (ImGui::BeginCombo("##solver", sc.name.c_str())) {
    for (const std::string& n : names)
      if (ImGui::Selectable(n.c_str(), n == sc.name)) sc.name = n;
    ImGui::EndCombo();
  }
  AdmmSettings& a = sc.admm;
  label("rho");
  slider_log("##rho", a.rho, 1e-6, 1e6);
  tooltip_if_hovered("ADMM step size");
  label("sigma");
  slider_log("##sigma", a.sigma, 1e-10, 1e-1, "%.2g");
  label("alpha");
  {
    double v = a.alpha;
    const double lo = 0.05, hi = 1.95;
    if (ImGui::SliderScalar("##alpha", ImGuiDataType_Double, &v, &lo, &hi, "%.3f")) a.alpha = v;
    tooltip_if_hovered("Over-relaxation, in (0, 2)");
  }
  label("eps_abs");
  slider_log("##eps_abs", a.eps_abs, 1e-9, 1e-1, "%.2g");
  label("eps_rel");
  slider_log("##eps_rel", a.eps_rel, 1e-9, 1e-1, "%.2g");
  label("max_iter");
  int it = a.max_iter;
  if (ImGui::SliderInt("##max_iter", &it, 1, 100000, "%d", ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_AlwaysClamp))
    a.max_iter = it;
  label("check every");
  int ci = a.check_interval;
  if (ImGui::SliderInt("##check", &ci, 1, 100, "%d iterations", ImGuiSliderFlags_AlwaysClamp)) a.check_interval = ci;
  label("warm start");
  ImGui::Checkbox("##warm", &a.warm_start);
}

void section_reference(GuiState& state) {
  if (!ImGui::CollapsingHeader("Reference")) return;
  ReferenceConfig& r = state.session.reference;
  ImGui::TextDisabled("%s%s%s", r.kind.c_str(), r.state.empty() ? "" : " on ", r.state.c_str());
  for (auto& [key, value] : r.params) {
    label(key.c_str());
    double v = value;
    if (ImGui::DragScalar(("##ref_" + key).c_str(), ImGuiDataType_Double, &v,
                          static_cast<float>(std::max(std::abs(value) * 0.005, 1e-3)), nullptr, nullptr, "%.4g"))
      value = v;
  }
}

void section_simulation(GuiState& state, const RobotModel* robot) {
  if (!ImGui::CollapsingHeader("Simulation and model")) return;
  SimulationConfig& s = state.session.simulation;
  label("plant");
  if (ImGui::BeginCombo("##plant", s.plant.c_str())) {
    for (const char* p : {"linear", "nonlinear"})
      if (ImGui::Selectable(p, s.plant == p)) s.plant = p;
    ImGui::EndCombo();
  }
  tooltip_if_hovered("linear: the discrete model the MPC plans on; nonlinear: the model's dynamics (RK4)");
  if (robot == nullptr) return;
  ImGui::TextDisabled("Model parameters (edits become overrides)");
  const ModelParameters defaults = robot->default_parameters();
  for (const Parameter& p : defaults.items()) {
    const auto it = state.session.parameters.find(p.name);
    double v = it != state.session.parameters.end() ? it->second : p.value;
    label(p.name.c_str());
    const std::string format = p.unit.empty() ? "%.4g" : "%.4g " + p.unit;
    if (ImGui::DragScalar(("##par_" + p.name).c_str(), ImGuiDataType_Double, &v,
                          static_cast<float>(std::max(std::abs(v) * 0.005, 1e-5)), nullptr, nullptr, format.c_str()))
      state.session.parameters[p.name] = v;
    if (!p.description.empty() || !p.source.empty())
      tooltip_if_hovered((p.description + (p.source.empty() ? "" : "\nSource: " + p.source)).c_str());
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
  const RobotModel* robot = ModelRegistry::builtin().find(state.session.model);
  section_header(state);
  ImGui::Spacing();
  section_weights(state, robot);
  section_timing(state);
  section_bounds(state, robot);
  section_solver(state);
  section_reference(state);
  section_simulation(state, robot);
  ImGui::End();
}

}  // namespace mpc::gui
