// The tuning panel's model section for models written in the session: the matrices (each entry
// editable) or the equations (each right-hand side editable), the discretization, and the
// model's diagnostics. An edit rebuilds the model at once; the run follows as for any edit.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/model/user_model.hpp"
#include "panels.hpp"

namespace mpc::gui {
namespace {

const ImVec4 kModelErrorColor(0.98f, 0.42f, 0.42f, 1.0f);
const char* const kMethods[] = {"zoh", "euler", "tustin", "foh"};

/// Rebuilds the session's model from its spec; keeps the message when the spec is refused (the
/// run then fails with the same message, and the last good run stays on screen).
void rebuild_model(GuiState& state) {
  Session& s = state.session;
  s.user_model.reset();
  state.model_error.clear();
  try {
    s.user_model = s.model_kind == "linear" ? make_linear_model(s.linear_model, s.model)
                                            : make_nonlinear_model(s.nonlinear_model, s.model);
  } catch (const InputError& e) {
    state.model_error = e.what();
  }
}

bool discretization_combo(std::string& method) {
  bool changed = false;
  ImGui::SetNextItemWidth(110.0f);
  if (ImGui::BeginCombo("discretization", method.c_str())) {
    for (const char* m : kMethods) {
      if (ImGui::Selectable(m, method == m)) {
        changed = method != m;
        method = m;
      }
    }
    ImGui::EndCombo();
  }
  tooltip_if_hovered(
      "How the continuous model becomes the MPC's discrete one: zoh exact for a held input; euler I + A dt; "
      "tustin the trapezoidal rule; foh the input ramping between samples (state x - Gamma2 u)");
  return changed;
}

/// One matrix as a grid of number fields; returns true when an entry changed (the matrix is
/// then written inline in the session).
bool matrix_grid(const char* name, MatrixSource& m, const std::vector<std::string>& rows,
                 const std::vector<std::string>& cols) {
  if (!m.given() || m.value.size() == 0) return false;
  ImGui::TextUnformatted(name);
  if (m.origin != MatrixSource::Origin::inline_rows) {
    ImGui::SameLine();
    ImGui::TextDisabled("(from %s)", m.file.c_str());
  }
  bool changed = false;
  const float spacing = ImGui::GetStyle().ItemSpacing.x;
  const float ncols = static_cast<float>(m.value.cols());
  const float w = std::clamp((ImGui::GetContentRegionAvail().x - spacing * (ncols - 1.0f)) / ncols, 28.0f, 72.0f);
  ImGui::PushID(name);
  for (Eigen::Index i = 0; i < m.value.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.value.cols(); ++j) {
      if (j > 0) ImGui::SameLine();
      ImGui::PushID(static_cast<int>(i * m.value.cols() + j));
      ImGui::SetNextItemWidth(w);
      double v = m.value(i, j);
      if (ImGui::InputDouble("##e", &v, 0.0, 0.0, "%.4g", ImGuiInputTextFlags_EnterReturnsTrue) && std::isfinite(v) &&
          v != m.value(i, j)) {
        m.value(i, j) = v;
        changed = true;
      }
      if (ImGui::IsItemHovered()) {
        const std::string tip = std::string(name) + "(" +
                                (static_cast<std::size_t>(i) < rows.size() ? rows[static_cast<std::size_t>(i)] : "") +
                                ", " +
                                (static_cast<std::size_t>(j) < cols.size() ? cols[static_cast<std::size_t>(j)] : "") +
                                "): press Enter to apply";
        ImGui::SetTooltip("%s", tip.c_str());
      }
      ImGui::PopID();
    }
  }
  ImGui::PopID();
  if (changed) {
    m.origin = MatrixSource::Origin::inline_rows;
    m.file.clear();
  }
  return changed;
}

void linear_model_editor(GuiState& state, const RobotModel* robot) {
  LinearModelSpec& spec = state.session.linear_model;
  bool changed = false;
  ImGui::TextDisabled("%s-time linear model", spec.discrete ? "discrete" : "continuous");
  if (!spec.discrete) changed |= discretization_combo(spec.discretization);
  const std::vector<std::string> states = robot ? robot->state_names : std::vector<std::string>{};
  const std::vector<std::string> inputs = robot ? robot->input_names : std::vector<std::string>{};
  std::vector<std::string> outputs;
  for (const SignalInfo& o : spec.outputs) outputs.push_back(o.name);
  changed |= matrix_grid("A", spec.A, states, states);
  changed |= matrix_grid("B", spec.B, states, inputs);
  changed |= matrix_grid("c", spec.c, states, {});
  changed |= matrix_grid("C", spec.C, outputs, states);
  changed |= matrix_grid("D", spec.D, outputs, inputs);
  if (changed) rebuild_model(state);
}

void nonlinear_model_editor(GuiState& state) {
  NonlinearModelSpec& spec = state.session.nonlinear_model;
  bool changed = discretization_combo(spec.discretization);
  ImGui::TextDisabled("d/dt of each state (Enter applies):");
  for (std::size_t i = 0; i < spec.dynamics.size() && i < spec.states.size(); ++i) {
    ImGui::PushID(static_cast<int>(i));
    char buf[2048];
    std::snprintf(buf, sizeof buf, "%s", spec.dynamics[i].c_str());
    ImGui::AlignTextToFramePadding();
    ImGui::Text("%s'", spec.states[i].name.c_str());
    ImGui::SameLine(90.0f);
    ImGui::SetNextItemWidth(-FLT_MIN);
    if (ImGui::InputText("##eq", buf, sizeof buf, ImGuiInputTextFlags_EnterReturnsTrue) && spec.dynamics[i] != buf) {
      spec.dynamics[i] = buf;
      changed = true;
    }
    tooltip_if_hovered(spec.dynamics[i].c_str());
    ImGui::PopID();
  }
  if (changed) rebuild_model(state);
}

std::string eigenvalue_text(const Eigen::VectorXcd& eig) {
  std::string text;
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    char buf[64];
    if (eig(i).imag() == 0.0)
      std::snprintf(buf, sizeof buf, "%s%.4g", i ? ", " : "", eig(i).real());
    else
      std::snprintf(buf, sizeof buf, "%s%.4g%+.4gi", i ? ", " : "", eig(i).real(), eig(i).imag());
    text += buf;
  }
  return text;
}

/// check_model's report of the shown run (re-run with every run, so it follows each edit).
void diagnostics(const GuiState& state) {
  if (!state.run || !state.run->model_report) return;
  const ModelReport& r = *state.run->model_report;
  ImGui::Spacing();
  ImGui::TextDisabled("Diagnostics (as mpcstudio-headless check)");
  if (r.has_continuous) ImGui::TextWrapped("eigenvalues [1/s]: %s", eigenvalue_text(r.continuous_eigenvalues).c_str());
  ImGui::TextWrapped("sampled: %s", eigenvalue_text(r.discrete_eigenvalues).c_str());
  ImGui::Text("controllable %d of %d, observable %d of %d", r.controllability_rank, r.nx, r.observability_rank, r.nx);
  if (r.has_continuous) ImGui::Text("dt |lambda|max = %.3g", r.dt_fastest);
  ImGui::Text("unconstrained loop at N = %d: radius %.4f", r.horizon, r.unconstrained_radius);
  for (const ModelFinding& f : r.findings) {
    if (f.severity != Severity::warning) continue;
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.75f, 0.3f, 1.0f));
    ImGui::TextWrapped("%s", f.message.c_str());
    ImGui::PopStyleColor();
  }
}

}  // namespace

void section_user_model(GuiState& state, const RobotModel* robot) {
  const Session& s = state.session;
  if (s.model_kind != "linear" && s.model_kind != "nonlinear") return;
  if (!ImGui::CollapsingHeader("Model", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::PushID("user_model");
  if (s.model_kind == "linear")
    linear_model_editor(state, robot);
  else
    nonlinear_model_editor(state);
  if (!state.model_error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kModelErrorColor);
    ImGui::TextWrapped("%s", state.model_error.c_str());
    ImGui::PopStyleColor();
  }
  diagnostics(state);
  ImGui::PopID();
}

}  // namespace mpc::gui
