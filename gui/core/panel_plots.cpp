// Plots panel: cursor controls, then one plot per state (actual vs reference, bounds) and
// one per input (with its bounds), on a shared time axis. At the cursor step the MPC's
// predicted trajectories over the horizon are overlaid, lighter than the actual run.
//
// [SECTION] Helpers
// [SECTION] State and input plots
// [SECTION] Panel
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "mpc/model/robot_model.hpp"
#include "panels.hpp"
#include "plot.hpp"

namespace mpc::gui {

namespace {

//-----------------------------------------------------------------------------
// [SECTION] Helpers
//-----------------------------------------------------------------------------

/// Row r of a column-major rows x cols matrix.
StridedSpan row_of(const Eigen::MatrixXd& m, int r) {
  return {m.data() + r, static_cast<int>(m.cols()), static_cast<int>(m.rows())};
}
template <typename Map>
StridedSpan row_of_map(const Map& m, int r) {
  return {m.data() + r, static_cast<int>(m.cols()), static_cast<int>(m.rows())};
}
StridedSpan span_of(const Eigen::VectorXd& v) { return {v.data(), static_cast<int>(v.size()), 1}; }
StridedSpan span_of(const std::vector<double>& v) { return {v.data(), static_cast<int>(v.size()), 1}; }

/// Visible time span and the steps inside it.
struct TimeWindow {
  double t0 = 0.0, t1 = 1.0;
  int k0 = 0, k1 = 0;
  StridedSpan part(StridedSpan s) const {
    if (s.count == 0) return s;
    const int a = std::clamp(k0, 0, s.count - 1), b = std::clamp(k1, a, s.count - 1);
    return {s.data + static_cast<long>(a) * s.stride, b - a + 1, s.stride};
  }
};

TimeWindow time_window(const GuiState& state, const Trace& tr) {
  TimeWindow w;
  const int last = tr.steps() - 1;
  const double a = tr.t(0), b = tr.t(last);
  w.t0 = a;
  w.t1 = b;
  w.k1 = last;
  if (state.time_window > 0.0 && state.time_window < b - a) {
    const double half = 0.5 * state.time_window;
    const double c = std::clamp(state.cursor_time, a + half, b - half);
    w.t0 = c - half;
    w.t1 = c + half;
    const double dt = tr.dt > 0 ? tr.dt : (b - a) / std::max(last, 1);
    w.k0 = std::clamp(static_cast<int>(std::floor((w.t0 - a) / dt)), 0, last);
    w.k1 = std::clamp(static_cast<int>(std::ceil((w.t1 - a) / dt)), w.k0, last);
  }
  return w;
}

void grow(double& lo, double& hi, StridedSpan s) {
  for (int i = 0; i < s.count; ++i) {
    const double v = s[i];
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
}

/// Includes a bound in the range when it is near the data (within one data span), so a far
/// bound does not flatten the curves.
void grow_bound(double& lo, double& hi, double b) {
  if (!std::isfinite(b) || std::abs(b) >= 1e19) return;
  const double span = std::max(hi - lo, 1e-9);
  if (b >= lo - span && b <= hi + span) {
    lo = std::min(lo, b);
    hi = std::max(hi, b);
  }
}

double bound_at(const Eigen::VectorXd& v, int i) {
  return i < v.size() && std::abs(v(i)) < 1e19 ? v(i) : std::numeric_limits<double>::quiet_NaN();
}

std::string unit_of(const std::vector<std::string>& units, int i) {
  return i < static_cast<int>(units.size()) && !units[static_cast<std::size_t>(i)].empty()
             ? "[" + units[static_cast<std::size_t>(i)] + "]"
             : std::string();
}

std::string name_of(const std::vector<std::string>& names, int i, const char* prefix) {
  return i < static_cast<int>(names.size()) ? names[static_cast<std::size_t>(i)]
                                            : std::string(prefix) + std::to_string(i);
}

/// Time stamps t_k + j dt, j = 0..count-1, into the scratch buffer.
StridedSpan horizon_times(PlotScratch& s, double t_k, double dt, int count) {
  s.times.resize(static_cast<std::size_t>(std::max(count, 0)));
  for (int j = 0; j < count; ++j) s.times[static_cast<std::size_t>(j)] = t_k + j * dt;
  return span_of(s.times);
}

/// Cursor line, click-drag to move it, and a hover read-out of the series at the mouse.
void cursor_and_hover(GuiState& state, Plot& plot, const Trace& tr, StridedSpan y, const char* name, StridedSpan ref,
                      bool has_ref) {
  plot.vline(state.cursor_time, colors::kCursor, 1.5f);
  if (plot.dragging()) {
    const double t = plot.x_at(ImGui::GetIO().MousePos.x);
    state.cursor_time = std::clamp(t, tr.t(0), tr.t(tr.steps() - 1));
    state.playing = false;
  }
  if (plot.hovered() && !plot.dragging() && tr.steps() > 0) {
    const double t = plot.x_at(ImGui::GetIO().MousePos.x);
    const double dt = tr.dt > 0 ? tr.dt : 1.0;
    const int k = std::clamp(static_cast<int>(std::lround((t - tr.t(0)) / dt)), 0, tr.steps() - 1);
    plot.vline(tr.t(k), IM_COL32(255, 255, 255, 60), 1.0f);
    ImGui::BeginTooltip();
    ImGui::Text("t = %.3f s", tr.t(k));
    ImGui::Text("%s = %.5g", name, y[k]);
    if (has_ref) ImGui::Text("reference = %.5g", ref[k]);
    ImGui::TextDisabled("click or drag to move the cursor");
    ImGui::EndTooltip();
  }
}

//-----------------------------------------------------------------------------
// [SECTION] State and input plots
//-----------------------------------------------------------------------------

void state_plot(GuiState& state, const Trace& tr, const MpcProblem& pb, const RobotModel* robot, int i, int k,
                const TimeWindow& win, ImVec2 size, bool bottom) {
  PlotScratch& s = state.scratch;
  const ViewFlags& v = state.view;
  const StridedSpan t = span_of(tr.t);
  const StridedSpan x = row_of(tr.x, i);
  const bool has_ref = v.reference && tr.x_ref.rows() > i && tr.x_ref.cols() == tr.steps();
  const StridedSpan r = has_ref ? row_of(tr.x_ref, i) : StridedSpan{};
  const bool has_est = v.estimate && tr.x_hat.rows() > i && tr.x_hat.cols() == tr.steps();

  PlotAxes ax;
  ax.x_min = win.t0;
  ax.x_max = win.t1;
  const std::string name = name_of(tr.state_names, i, "x");
  ax.title = name;
  ax.y_label = robot != nullptr ? unit_of(robot->state_units, i) : std::string();
  ax.x_label = bottom ? "time [s]" : "";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  grow(lo, hi, win.part(x));
  if (has_ref) grow(lo, hi, win.part(r));
  if (has_est) grow(lo, hi, win.part(row_of(tr.x_hat, i)));
  const double bmin = bound_at(pb.x_min, i), bmax = bound_at(pb.x_max, i);
  if (v.bounds) {
    grow_bound(lo, hi, bmin);
    grow_bound(lo, hi, bmax);
  }
  pad_range(lo, hi);
  ax.y_min = lo;
  ax.y_max = hi;

  Plot plot;
  if (!begin_plot(plot, "##plot", size, ax)) return;
  const ImU32 col = colors::series(i);
  const int N = tr.horizon;
  const bool pred = v.prediction && N > 0 && tr.pred_x.rows() == tr.nx * (N + 1) && k < tr.pred_x.cols();
  if (pred) plot.shade_x(tr.t(k), tr.t(k) + N * tr.dt, colors::kHorizon);
  if (v.bounds) {
    plot.hline("bounds", bmin, colors::kBound, 1.5f, true);
    plot.hline("bounds", bmax, colors::kBound, 1.5f, true);
  }
  if (has_ref) plot.line("reference", t, r, colors::kReference, 1.0f, s, true);
  if (has_est)
    plot.line("estimate", t, row_of(tr.x_hat, i), colors::with_alpha(colors::lighter(col, 0.3f), 160), 1.0f, s);
  plot.line(name.c_str(), t, x, col, 2.0f, s);
  if (pred) {
    const auto P = tr.predicted_states(k);
    const StridedSpan pt = horizon_times(s, tr.t(k), tr.dt, N + 1);
    const ImU32 pc = colors::with_alpha(colors::lighter(col, 0.45f), 225);
    plot.line("predicted", pt, row_of_map(P, i), pc, 1.0f, s);
    plot.markers(pt, row_of_map(P, i), pc, 2.0f);
    plot.legend_entry("predicted", pc, false, true);
  }
  cursor_and_hover(state, plot, tr, x, name.c_str(), r, has_ref);
  end_plot(plot);
}

void input_plot(GuiState& state, const Trace& tr, const MpcProblem& pb, const RobotModel* robot, int j, int k,
                const TimeWindow& win, ImVec2 size, bool bottom) {
  PlotScratch& s = state.scratch;
  const ViewFlags& v = state.view;
  const StridedSpan t = span_of(tr.t);
  const StridedSpan u = row_of(tr.u, j);

  PlotAxes ax;
  ax.x_min = win.t0;
  ax.x_max = win.t1;
  const std::string name = name_of(tr.input_names, j, "u");
  ax.title = name + " (input)";
  ax.y_label = robot != nullptr ? unit_of(robot->input_units, j) : std::string();
  ax.x_label = bottom ? "time [s]" : "";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  grow(lo, hi, win.part(u));
  const double bmin = bound_at(pb.u_min, j), bmax = bound_at(pb.u_max, j);
  if (v.bounds) {
    grow_bound(lo, hi, bmin);
    grow_bound(lo, hi, bmax);
  }
  pad_range(lo, hi);
  ax.y_min = lo;
  ax.y_max = hi;

  Plot plot;
  if (!begin_plot(plot, "##plot", size, ax)) return;
  const ImU32 col = colors::series(tr.nx + j);
  const int N = tr.horizon;
  const bool pred = v.prediction && N > 0 && tr.pred_u.rows() == tr.nu * N && k < tr.pred_u.cols();
  if (pred) plot.shade_x(tr.t(k), tr.t(k) + N * tr.dt, colors::kHorizon);
  if (v.bounds) {
    plot.hline("bounds", bmin, colors::kBound, 1.5f, true);
    plot.hline("bounds", bmax, colors::kBound, 1.5f, true);
  }
  plot.line(name.c_str(), t, u, col, 2.0f, s);
  if (pred) {
    const auto U = tr.predicted_inputs(k);
    const StridedSpan pt = horizon_times(s, tr.t(k), tr.dt, N);
    const ImU32 pc = colors::with_alpha(colors::lighter(col, 0.45f), 225);
    plot.stairs("predicted", pt, row_of_map(U, j), tr.dt, pc, 1.0f, s);
  }
  cursor_and_hover(state, plot, tr, u, name.c_str(), StridedSpan{}, false);
  end_plot(plot);
}

/// A derived signal of the plant (Plant::outputs: the Tumbller's motor voltage, a user model's y).
void output_plot(GuiState& state, const Trace& tr, int j, const TimeWindow& win, ImVec2 size, bool bottom) {
  PlotScratch& s = state.scratch;
  const StridedSpan t = span_of(tr.t);
  const StridedSpan y = row_of(tr.outputs, j);
  PlotAxes ax;
  ax.x_min = win.t0;
  ax.x_max = win.t1;
  const std::string name = name_of(tr.output_names, j, "y");
  ax.title = name + " (output)";
  ax.y_label = unit_of(tr.output_units, j);
  ax.x_label = bottom ? "time [s]" : "";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  grow(lo, hi, win.part(y));
  pad_range(lo, hi);
  ax.y_min = lo;
  ax.y_max = hi;
  Plot plot;
  if (!begin_plot(plot, "##plot", size, ax)) return;
  plot.line(name.c_str(), t, y, colors::series(tr.nx + tr.nu + j), 2.0f, s);
  cursor_and_hover(state, plot, tr, y, name.c_str(), StridedSpan{}, false);
  end_plot(plot);
}

}  // namespace

void draw_plot_stack(GuiState& state, const Trace& tr, const MpcProblem& problem, const RobotModel* robot) {
  if (tr.steps() < 2) {
    ImGui::TextDisabled("The run has fewer than two steps.");
    return;
  }
  const int n_out = tr.outputs.cols() == tr.steps() ? static_cast<int>(tr.outputs.rows()) : 0;
  const int count = tr.nx + tr.nu + n_out;
  const float spacing = ImGui::GetStyle().ItemSpacing.y;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float h = std::max(130.0f, (avail.y - spacing * static_cast<float>(count - 1)) / static_cast<float>(count));
  // Each plot in its own child window: its own draw list, so no single list nears the
  // 16-bit index limit however many plots there are.
  const float w =
      avail.x - (h * count + spacing * (count - 1) > avail.y + 1.0f ? ImGui::GetStyle().ScrollbarSize : 0.0f);
  const int k = cursor_step(state, tr);
  const TimeWindow win = time_window(state, tr);
  const ImGuiWindowFlags child = ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse;
  for (int i = 0; i < count; ++i) {
    ImGui::PushID(i);
    ImGui::BeginChild("##plot_child", ImVec2(w, h), false, child);
    const ImVec2 size = ImGui::GetContentRegionAvail();
    if (i < tr.nx)
      state_plot(state, tr, problem, robot, i, k, win, size, i == count - 1);
    else if (i < tr.nx + tr.nu)
      input_plot(state, tr, problem, robot, i - tr.nx, k, win, size, i == count - 1);
    else
      output_plot(state, tr, i - tr.nx - tr.nu, win, size, i == count - 1);
    ImGui::EndChild();
    ImGui::PopID();
  }
}

//-----------------------------------------------------------------------------
// [SECTION] Panel
//-----------------------------------------------------------------------------

void draw_plots_panel(GuiState& state, const StudioRun* run, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Closed-loop run", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  if (run == nullptr || run->trace.steps() < 2) {
    ImGui::TextDisabled("No run to show yet.");
    if (!state.run_error.empty()) ImGui::TextColored(ImVec4(0.98f, 0.42f, 0.42f, 1.0f), "%s", state.run_error.c_str());
    ImGui::End();
    return;
  }
  const Trace& tr = run->trace;
  // Toolbar: play, cursor, overlays.
  if (ImGui::Button(state.playing ? "Pause" : "Play", ImVec2(56, 0))) state.playing = !state.playing;
  ImGui::SameLine();
  const double t0 = tr.t(0), t1 = tr.t(tr.steps() - 1);
  double t = state.cursor_time;
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted("cursor");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(std::max(120.0f, ImGui::GetContentRegionAvail().x - 540.0f));
  if (ImGui::SliderScalar("##cursor", ImGuiDataType_Double, &t, &t0, &t1, "%.2f s")) {
    state.cursor_time = t;
    state.playing = false;
  }
  tooltip_if_hovered("Time cursor: the MPC's predicted horizon at this instant is overlaid on the plots");
  ImGui::SameLine();
  {
    struct Span {
      const char* label;
      double seconds;
    };
    constexpr Span spans[] = {{"whole run", 0.0}, {"10 s", 10.0}, {"4 s", 4.0}, {"1 s", 1.0}, {"0.4 s", 0.4}};
    const char* current = "custom";
    for (const Span& sp : spans)
      if (sp.seconds == state.time_window) current = sp.label;
    ImGui::SetNextItemWidth(100.0f);
    if (ImGui::BeginCombo("##window", current)) {
      for (const Span& sp : spans)
        if (ImGui::Selectable(sp.label, sp.seconds == state.time_window)) state.time_window = sp.seconds;
      ImGui::EndCombo();
    }
    tooltip_if_hovered("Visible time span, centred on the cursor");
  }
  // Overlay toggles continue the row while they fit, then wrap.
  const auto toggle = [](const char* label, bool* v) {
    const ImGuiStyle& st = ImGui::GetStyle();
    const float w = ImGui::GetFrameHeight() + st.ItemInnerSpacing.x + ImGui::CalcTextSize(label).x;
    ImGui::SameLine();
    if (ImGui::GetContentRegionAvail().x < w) ImGui::NewLine();
    ImGui::Checkbox(label, v);
  };
  toggle("prediction", &state.view.prediction);
  toggle("reference", &state.view.reference);
  toggle("bounds", &state.view.bounds);
  toggle("estimate", &state.view.estimate);
  tooltip_if_hovered("Show the estimate the controller used");
  if (!state.run_error.empty()) {  // visible wherever the tuning panel is scrolled
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.98f, 0.42f, 0.42f, 1.0f));
    ImGui::TextWrapped("%s  (showing the last good run)", state.run_error.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::Spacing();
  draw_plot_stack(state, tr, run->scenario.problem, run->scenario.robot.get());
  ImGui::End();
}

}  // namespace mpc::gui
