// Robot panel: a side view of a cart-pole robot (the Tumbller) at the cursor time, with its
// reference position, the pose predicted at the end of the horizon and the applied force.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "panels.hpp"
#include "plot.hpp"

namespace mpc::gui {

namespace {

// Drawn sizes [m], about 1.3 times the real robot's so it reads well next to its travel.
constexpr double kWheelRadius = 0.042;
constexpr double kBodyLength = 0.22;  ///< axle to top of the body
constexpr double kBodyWidth = 0.065;

int index_of(const std::vector<std::string>& names, const char* name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

struct View {
  ImVec2 origin;      ///< pixel of world x = x0 on the ground
  double x0 = 0.0;    ///< world x at origin [m]
  float scale = 1.0;  ///< [px/m]
  ImVec2 at(double x, double h) const {
    return {origin.x + static_cast<float>((x - x0) * scale), origin.y - static_cast<float>(h * scale)};
  }
};

/// Wheel, spoke (rolling with x) and the body tilted by theta (positive leans towards +x).
void draw_robot(ImDrawList* dl, const View& v, double x, double theta, ImU32 body, ImU32 wheel, bool outline) {
  const ImVec2 axle = v.at(x, kWheelRadius);
  const float rw = static_cast<float>(kWheelRadius * v.scale);
  const double s = std::sin(theta), c = std::cos(theta);
  const auto body_pt = [&](double along, double across) {
    return v.at(x + along * s + across * c, kWheelRadius + along * c - across * s);
  };
  const double hw = kBodyWidth * 0.5;
  const ImVec2 q[4] = {body_pt(0.0, -hw), body_pt(kBodyLength, -hw), body_pt(kBodyLength, hw), body_pt(0.0, hw)};
  if (outline) {
    dl->AddQuad(q[0], q[1], q[2], q[3], body, 1.5f);
    dl->AddCircle(axle, rw, wheel, 24, 1.5f);
    return;
  }
  dl->AddQuadFilled(q[0], q[1], q[2], q[3], body);
  dl->AddQuad(q[0], q[1], q[2], q[3], colors::lighter(body, 0.35f), 1.0f);
  // Battery/board stripes across the body.
  for (double a : {0.45, 0.75}) dl->AddLine(body_pt(kBodyLength * a, -hw), body_pt(kBodyLength * a, hw), colors::lighter(body, 0.25f), 1.0f);
  dl->AddCircleFilled(axle, rw, wheel, 32);
  dl->AddCircle(axle, rw, IM_COL32(150, 155, 165, 255), 32, 1.5f);
  const double roll = x / kWheelRadius;
  for (int i = 0; i < 3; ++i) {
    const double a = roll + i * 2.0943951;
    dl->AddLine(axle, ImVec2(axle.x + rw * 0.85f * static_cast<float>(std::cos(a)), axle.y + rw * 0.85f * static_cast<float>(std::sin(a))),
                IM_COL32(150, 155, 165, 255), 1.5f);
  }
  dl->AddCircleFilled(axle, 3.0f, IM_COL32(210, 212, 218, 255));
}

}  // namespace

void draw_robot_panel(GuiState& state, const StudioRun* run, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Robot", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  if (run == nullptr || run->trace.steps() == 0) {
    ImGui::TextDisabled("No run yet.");
    ImGui::End();
    return;
  }
  const Trace& tr = run->trace;
  // Cart-pole robots only: position x and pendulum angle theta with their rates.
  const int ix = index_of(tr.state_names, "x"), ith = index_of(tr.state_names, "theta");
  if (tr.nx != 4 || ix < 0 || ith < 0 || index_of(tr.state_names, "x_dot") < 0 ||
      index_of(tr.state_names, "theta_dot") < 0) {
    ImGui::TextDisabled("No side view for this model (cart-pole robots only).");
    ImGui::End();
    return;
  }
  const int k = cursor_step(state, tr);
  const double x = tr.x(ix, k), theta = tr.x(ith, k);
  const double F = tr.nu > 0 ? tr.u(0, k) : 0.0;

  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const ImVec2 size(std::max(ImGui::GetContentRegionAvail().x, 60.0f), std::max(ImGui::GetContentRegionAvail().y, 60.0f));
  ImGui::InvisibleButton("##robot_canvas", size);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p1(p0.x + size.x, p0.y + size.y);
  dl->AddRectFilled(p0, p1, colors::kPlotBg);
  dl->PushClipRect(p0, p1, true);

  // World window: the whole run's positions (and references), padded.
  double lo = tr.x.row(ix).minCoeff(), hi = tr.x.row(ix).maxCoeff();
  if (tr.x_ref.rows() > ix) {
    lo = std::min(lo, tr.x_ref.row(ix).minCoeff());
    hi = std::max(hi, tr.x_ref.row(ix).maxCoeff());
  }
  const double mid = 0.5 * (lo + hi), half = std::max(0.5 * (hi - lo) + 0.12, 0.25);
  View v;
  v.scale = std::min(static_cast<float>(size.x / (2.0 * half)), (size.y - 46.0f) / static_cast<float>(kBodyLength + 2 * kWheelRadius + 0.06));
  v.x0 = mid;
  v.origin = ImVec2(p0.x + size.x * 0.5f, p1.y - 26.0f);

  // Ground with ticks every 0.1 m.
  dl->AddLine(ImVec2(p0.x, v.origin.y), ImVec2(p1.x, v.origin.y), IM_COL32(120, 126, 138, 255), 1.5f);
  const double wl = mid - size.x * 0.5 / v.scale, wr = mid + size.x * 0.5 / v.scale;
  for (double g : nice_ticks(wl, wr, std::max(2, static_cast<int>(size.x / 70.0f)))) {
    const ImVec2 a = v.at(g, 0.0);
    dl->AddLine(a, ImVec2(a.x, a.y + 5.0f), IM_COL32(120, 126, 138, 255));
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2g", g);
    const float tw = ImGui::CalcTextSize(buf).x;
    if (a.x - tw * 0.5f < p0.x + 2.0f || a.x + tw * 0.5f > p1.x - 2.0f) continue;  // would be clipped
    dl->AddText(ImVec2(a.x - tw * 0.5f, a.y + 6.0f), colors::kAxisText, buf);
  }

  // Reference position.
  if (tr.x_ref.rows() > ix) {
    const ImVec2 r = v.at(tr.x_ref(ix, k), 0.0);
    for (float y = r.y; y > p0.y + 2.0f * ImGui::GetFontSize() + 16.0f; y -= 9.0f) dl->AddLine(ImVec2(r.x, y), ImVec2(r.x, y - 5.0f), colors::kReference, 1.0f);
    dl->AddTriangleFilled(ImVec2(r.x, r.y - 1.0f), ImVec2(r.x - 5.0f, r.y + 7.0f), ImVec2(r.x + 5.0f, r.y + 7.0f), colors::kReference);
  }
  // Pose predicted at the end of the horizon.
  if (state.view.prediction && tr.horizon > 0 && tr.pred_x.rows() == tr.nx * (tr.horizon + 1)) {
    const auto P = tr.predicted_states(k);
    const ImU32 ghost = colors::with_alpha(colors::lighter(colors::series(ix), 0.5f), 120);
    draw_robot(dl, v, P(ix, tr.horizon), P(ith, tr.horizon), ghost, ghost, true);
  }
  draw_robot(dl, v, x, theta, IM_COL32(58, 96, 150, 255), IM_COL32(36, 38, 44, 255), false);

  // Applied force as an arrow at the axle, scaled by the input bound (or 1 N).
  const MpcProblem& pb = run->scenario.problem;
  double fmax = 1.0;
  if (pb.u_max.size() > 0 && std::abs(pb.u_max(0)) < 1e19) fmax = std::max(std::abs(pb.u_max(0)), 1e-9);
  const float len = static_cast<float>(std::clamp(F / fmax, -1.5, 1.5) * size.x * 0.12);
  const ImVec2 axle = v.at(x, kWheelRadius);
  if (std::abs(len) > 2.0f) {
    const ImU32 fc = colors::series(tr.nx);
    const ImVec2 tip(axle.x + len, axle.y);
    dl->AddLine(axle, tip, fc, 2.5f);
    const float d = len > 0 ? -7.0f : 7.0f;
    dl->AddTriangleFilled(tip, ImVec2(tip.x + d, tip.y - 4.5f), ImVec2(tip.x + d, tip.y + 4.5f), fc);
  }

  char buf[160];
  std::snprintf(buf, sizeof buf, "t = %.2f s    x = %.3f m", tr.t(k), x);
  dl->AddText(ImVec2(p0.x + 8.0f, p0.y + 6.0f), colors::kAxisText, buf);
  std::snprintf(buf, sizeof buf, "\xce\xb8 = %.2f\xc2\xb0    %s = %.3f", theta * 57.29577951308232,
                tr.input_names.empty() ? "u" : tr.input_names[0].c_str(), F);
  dl->AddText(ImVec2(p0.x + 8.0f, p0.y + 8.0f + ImGui::GetFontSize()), colors::kAxisText, buf);
  dl->PopClipRect();
  ImGui::End();
}

}  // namespace mpc::gui
