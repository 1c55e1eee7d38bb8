// Robot panel: the robot at the cursor time, drawn by model (robot_view.hpp picks the view):
// a cart-pole side view (Tumbller), a ballbot side view (ball rolling, body leaning), top and
// side views of a path with its reference and the predicted horizon (quadrotor: x-y and x-z;
// 3D ballbot: ball path and the x-plane side view; differential drive: x-y with heading), or
// the state at the cursor as bars for any other model.
//
// [SECTION] Drawing helpers
// [SECTION] Cart-pole side view
// [SECTION] Ballbot side view
// [SECTION] Top and side views of a path
// [SECTION] State bars
// [SECTION] Panel
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "panels.hpp"
#include "plot.hpp"
#include "robot_view.hpp"

namespace mpc::gui {

namespace {

constexpr double kRadToDeg = 57.29577951308232;

/// A value for a read-out: no "-0.00" for a tiny negative number.
double shown(double v, double resolution = 0.005) { return std::abs(v) < resolution ? 0.0 : v; }
constexpr ImU32 kGround = IM_COL32(120, 126, 138, 255);
constexpr ImU32 kBody = IM_COL32(58, 96, 150, 255);
constexpr ImU32 kWheel = IM_COL32(36, 38, 44, 255);
constexpr ImU32 kSpoke = IM_COL32(150, 155, 165, 255);

//-----------------------------------------------------------------------------
// [SECTION] Drawing helpers
//-----------------------------------------------------------------------------

/// Canvas rectangle of the panel's remaining content region.
struct Canvas {
  ImDrawList* dl = nullptr;
  ImVec2 p0, p1;
};

Canvas begin_canvas(const char* id) {
  Canvas c;
  c.p0 = ImGui::GetCursorScreenPos();
  const ImVec2 size(std::max(ImGui::GetContentRegionAvail().x, 60.0f),
                    std::max(ImGui::GetContentRegionAvail().y, 60.0f));
  ImGui::InvisibleButton(id, size);
  c.p1 = ImVec2(c.p0.x + size.x, c.p0.y + size.y);
  c.dl = ImGui::GetWindowDrawList();
  return c;
}

void panel_background(ImDrawList* dl, ImVec2 p0, ImVec2 p1) {
  dl->AddRectFilled(p0, p1, colors::kPlotBg);
  dl->AddRect(p0, p1, colors::kFrame);
}

/// Dashed polyline through pixel points (5 px on, 4 px off).
void dashed_polyline(ImDrawList* dl, const ImVec2* pts, int n, ImU32 col, float thickness) {
  constexpr float on = 5.0f, off = 4.0f;
  float phase = 0.0f;  // distance into the current on+off period
  for (int i = 0; i + 1 < n; ++i) {
    const ImVec2 a = pts[i], b = pts[i + 1];
    const float dx = b.x - a.x, dy = b.y - a.y, len = std::sqrt(dx * dx + dy * dy);
    float s = 0.0f;
    while (s < len) {
      const bool drawing = phase < on;
      const float step = std::min(len - s, drawing ? on - phase : on + off - phase);
      if (drawing) {
        const float s1 = s + step;
        dl->AddLine(ImVec2(a.x + dx * s / len, a.y + dy * s / len), ImVec2(a.x + dx * s1 / len, a.y + dy * s1 / len),
                    col, thickness);
      }
      s += step;
      phase += step;
      if (phase >= on + off) phase = 0.0f;
    }
  }
}

/// A planar quantity read from trace storage: scale · (M(a, k) + M(b, k)) (b < 0: one row).
struct Axis {
  int a = -1, b = -1;
  double scale = 1.0;
  bool valid() const { return a >= 0; }
  template <typename M>
  double at(const M& m, int k) const {
    if (a < 0 || a >= m.rows() || k < 0 || k >= m.cols()) return 0.0;
    return scale * (m(a, k) + (b >= 0 && b < m.rows() ? m(b, k) : 0.0));
  }
};

/// Pixels of the path (ax, ay) over columns [k0, k1] of `m`, skipping points closer than 1.5 px
/// to the last one kept (keeps the draw list small for long runs).
template <typename M>
void path_pixels(const WorldToScreen& v, const M& m, const Axis& ax, const Axis& ay, int k0, int k1,
                 std::vector<ImVec2>& out) {
  out.clear();
  for (int k = std::max(k0, 0); k <= k1 && k < m.cols(); ++k) {
    const ImVec2 p = v.at(ax.at(m, k), ay.at(m, k));
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    if (!out.empty() && k != k1) {
      const float dx = p.x - out.back().x, dy = p.y - out.back().y;
      if (dx * dx + dy * dy < 2.25f) continue;
    }
    out.push_back(p);
  }
}

void text_lines(ImDrawList* dl, ImVec2 at, std::initializer_list<const char*> lines) {
  for (const char* l : lines) {
    dl->AddText(at, colors::kAxisText, l);
    at.y += ImGui::GetFontSize() + 1.0f;
  }
}

/// Grid lines and tick labels over a view's visible world rectangle.
void world_grid(ImDrawList* dl, const WorldToScreen& v, ImVec2 p0, ImVec2 p1, const char* x_label,
                const char* y_label) {
  const double wx0 = v.world_x(p0.x), wx1 = v.world_x(p1.x), wy0 = v.world_y(p1.y), wy1 = v.world_y(p0.y);
  const int nx = std::max(2, static_cast<int>((p1.x - p0.x) / 70.0f)),
            ny = std::max(2, static_cast<int>((p1.y - p0.y) / 45.0f));
  char buf[32];
  for (double g : nice_ticks(wx0, wx1, nx)) {
    const float x = v.at(g, 0.0).x;
    dl->AddLine(ImVec2(x, p0.y), ImVec2(x, p1.y), colors::kGrid);
    std::snprintf(buf, sizeof buf, "%.3g", std::abs(g) < 1e-12 ? 0.0 : g);
    const float tw = ImGui::CalcTextSize(buf).x;
    if (x - tw * 0.5f > p0.x + 2.0f && x + tw * 0.5f < p1.x - 2.0f)
      dl->AddText(ImVec2(x - tw * 0.5f, p1.y - ImGui::GetFontSize() - 2.0f), colors::with_alpha(colors::kAxisText, 150),
                  buf);
  }
  for (double g : nice_ticks(wy0, wy1, ny)) {
    const float y = v.at(0.0, g).y;
    dl->AddLine(ImVec2(p0.x, y), ImVec2(p1.x, y), colors::kGrid);
    std::snprintf(buf, sizeof buf, "%.3g", std::abs(g) < 1e-12 ? 0.0 : g);
    if (y - ImGui::GetFontSize() > p0.y + 2.0f * ImGui::GetFontSize() && y < p1.y - 2.0f * ImGui::GetFontSize())
      dl->AddText(ImVec2(p0.x + 3.0f, y - ImGui::GetFontSize()), colors::with_alpha(colors::kAxisText, 150), buf);
  }
  const float xw = ImGui::CalcTextSize(x_label).x;
  dl->AddText(ImVec2(p1.x - xw - 4.0f, p1.y - 2.0f * ImGui::GetFontSize() - 3.0f), colors::kAxisText, x_label);
  dl->AddText(ImVec2(p0.x + 4.0f, p0.y + ImGui::GetFontSize() + 4.0f), colors::kAxisText, y_label);
}

/// Ground line with ticks and labels along x (side views).
void ground(ImDrawList* dl, const WorldToScreen& v, ImVec2 p0, ImVec2 p1) {
  const ImVec2 g0 = v.at(v.world_x(p0.x), 0.0);
  dl->AddLine(ImVec2(p0.x, g0.y), ImVec2(p1.x, g0.y), kGround, 1.5f);
  const int n = std::max(2, static_cast<int>((p1.x - p0.x) / 70.0f));
  for (double g : nice_ticks(v.world_x(p0.x), v.world_x(p1.x), n)) {
    const ImVec2 a = v.at(g, 0.0);
    dl->AddLine(a, ImVec2(a.x, a.y + 5.0f), kGround);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", std::abs(g) < 1e-12 ? 0.0 : g);
    const float tw = ImGui::CalcTextSize(buf).x;
    if (a.x - tw * 0.5f < p0.x + 2.0f || a.x + tw * 0.5f > p1.x - 2.0f) continue;  // would be clipped
    dl->AddText(ImVec2(a.x - tw * 0.5f, a.y + 6.0f), colors::kAxisText, buf);
  }
}

/// Reference position on the ground: dashed vertical line and a triangle.
void ground_reference(ImDrawList* dl, ImVec2 r, float top) {
  for (float y = r.y; y > top; y -= 9.0f)
    dl->AddLine(ImVec2(r.x, y), ImVec2(r.x, std::max(y - 5.0f, top)), colors::kReference, 1.0f);
  dl->AddTriangleFilled(ImVec2(r.x, r.y - 1.0f), ImVec2(r.x - 5.0f, r.y + 7.0f), ImVec2(r.x + 5.0f, r.y + 7.0f),
                        colors::kReference);
}

/// Horizontal arrow (an applied force) of signed length `len` [px] from `at`.
void force_arrow(ImDrawList* dl, ImVec2 at, float len, ImU32 col) {
  if (std::abs(len) <= 2.0f) return;
  const ImVec2 tip(at.x + len, at.y);
  dl->AddLine(at, tip, col, 2.5f);
  const float d = len > 0 ? -7.0f : 7.0f;
  dl->AddTriangleFilled(tip, ImVec2(tip.x + d, tip.y - 4.5f), ImVec2(tip.x + d, tip.y + 4.5f), col);
}

/// Arrow from a to b with a head at b.
void arrow(ImDrawList* dl, ImVec2 a, ImVec2 b, ImU32 col, float thickness) {
  const float dx = b.x - a.x, dy = b.y - a.y, len = std::sqrt(dx * dx + dy * dy);
  if (len < 3.0f) return;
  dl->AddLine(a, b, col, thickness);
  const float ux = dx / len, uy = dy / len, h = std::min(7.0f, 0.5f * len);
  dl->AddTriangleFilled(b, ImVec2(b.x - ux * h - uy * h * 0.6f, b.y - uy * h + ux * h * 0.6f),
                        ImVec2(b.x - ux * h + uy * h * 0.6f, b.y - uy * h - ux * h * 0.6f), col);
}

double parameter_or(const StudioRun& run, const char* name, double fallback) {
  try {
    const double v = run.scenario.parameters.get(name);
    return std::isfinite(v) && v > 0 ? v : fallback;
  } catch (const std::exception&) {
    return fallback;
  }
}

bool has_prediction(const GuiState& state, const Trace& tr, int k) {
  return state.view.prediction && tr.horizon > 0 && tr.pred_x.rows() == tr.nx * (tr.horizon + 1) &&
         k < tr.pred_x.cols();
}

bool has_reference(const Trace& tr) { return tr.x_ref.rows() == tr.nx && tr.x_ref.cols() == tr.steps(); }

//-----------------------------------------------------------------------------
// [SECTION] Cart-pole side view
//-----------------------------------------------------------------------------

// Drawn sizes [m], about 1.3 times the real robot's so it reads well next to its travel.
constexpr double kWheelRadius = 0.042;
constexpr double kBodyLength = 0.22;  ///< axle to top of the body
constexpr double kBodyWidth = 0.065;

/// Wheel, spoke (rolling with x) and the body tilted by theta (positive leans towards +x).
void draw_cart_pole_robot(ImDrawList* dl, const WorldToScreen& v, double x, double theta, ImU32 body, ImU32 wheel,
                          bool outline) {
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
  for (double a : {0.45, 0.75})
    dl->AddLine(body_pt(kBodyLength * a, -hw), body_pt(kBodyLength * a, hw), colors::lighter(body, 0.25f), 1.0f);
  dl->AddCircleFilled(axle, rw, wheel, 32);
  dl->AddCircle(axle, rw, kSpoke, 32, 1.5f);
  const double roll = x / kWheelRadius;
  for (int i = 0; i < 3; ++i) {
    const double a = roll + i * 2.0943951;
    dl->AddLine(axle,
                ImVec2(axle.x + rw * 0.85f * static_cast<float>(std::cos(a)),
                       axle.y + rw * 0.85f * static_cast<float>(std::sin(a))),
                kSpoke, 1.5f);
  }
  dl->AddCircleFilled(axle, 3.0f, IM_COL32(210, 212, 218, 255));
}

void draw_cart_pole(const GuiState& state, const StudioRun& run, const Canvas& cv) {
  const Trace& tr = run.trace;
  const int ix = index_of(tr.state_names, "x"), ith = index_of(tr.state_names, "theta");
  const int k = cursor_step(state, tr);
  const double x = tr.x(ix, k), theta = tr.x(ith, k);
  const double F = tr.nu > 0 ? tr.u(0, k) : 0.0;
  const ImVec2 p0 = cv.p0, p1 = cv.p1;
  const ImVec2 size(p1.x - p0.x, p1.y - p0.y);
  ImDrawList* dl = cv.dl;

  // World window: the whole run's positions (and references), padded.
  WorldBox box;
  for (int j = 0; j < tr.steps(); ++j) {
    box.add(tr.x(ix, j), 0.0);
    if (has_reference(tr)) box.add(tr.x_ref(ix, j), 0.0);
  }
  const double mid = 0.5 * (box.x_min + box.x_max), half = std::max(0.5 * (box.x_max - box.x_min) + 0.12, 0.25);
  WorldToScreen v;
  v.scale = std::min(size.x / (2.0 * half), (size.y - 46.0) / (kBodyLength + 2 * kWheelRadius + 0.06));
  v.cx = mid;
  v.cy = 0.0;
  v.centre = ImVec2(p0.x + size.x * 0.5f, p1.y - 26.0f);

  ground(dl, v, p0, p1);
  if (has_reference(tr)) ground_reference(dl, v.at(tr.x_ref(ix, k), 0.0), p0.y + 2.0f * ImGui::GetFontSize() + 16.0f);
  // Pose predicted at the end of the horizon.
  if (has_prediction(state, tr, k)) {
    const auto P = tr.predicted_states(k);
    const ImU32 ghost = colors::with_alpha(colors::lighter(colors::series(ix), 0.5f), 120);
    draw_cart_pole_robot(dl, v, P(ix, tr.horizon), P(ith, tr.horizon), ghost, ghost, true);
  }
  draw_cart_pole_robot(dl, v, x, theta, kBody, kWheel, false);

  // Applied force as an arrow at the axle, scaled by the input bound (or 1 N).
  const MpcProblem& pb = run.scenario.problem;
  double fmax = 1.0;
  if (pb.u_max.size() > 0 && std::abs(pb.u_max(0)) < 1e19) fmax = std::max(std::abs(pb.u_max(0)), 1e-9);
  force_arrow(dl, v.at(x, kWheelRadius), static_cast<float>(std::clamp(F / fmax, -1.5, 1.5) * size.x * 0.12),
              colors::series(tr.nx));

  char l1[160], l2[160];
  std::snprintf(l1, sizeof l1, "t = %.2f s    x = %.3f m", tr.t(k), shown(x, 5e-4));
  std::snprintf(l2, sizeof l2, "\xce\xb8 = %.2f\xc2\xb0    %s = %.3f", shown(theta * kRadToDeg),
                tr.input_names.empty() ? "u" : tr.input_names[0].c_str(), shown(F, 5e-4));
  text_lines(dl, ImVec2(p0.x + 8.0f, p0.y + 6.0f), {l1, l2});
}

//-----------------------------------------------------------------------------
// [SECTION] Ballbot side view
//-----------------------------------------------------------------------------

/// Ball (with spokes turning by ψ) and body rod leaning by phi; `outline` for the predicted ghost.
void draw_ballbot_robot(ImDrawList* dl, const WorldToScreen& v, const BallbotPose& p, double radius, double com,
                        ImU32 body, bool outline) {
  const ImVec2 c = v.at(p.ball_x, p.ball_y), top = v.at(p.top_x, p.top_y);
  const float rb = std::max(static_cast<float>(radius * v.scale), 3.0f);
  const float bw = std::max(static_cast<float>(0.09 * v.scale), 4.0f);  // body width (≈ 0.09 m)
  const float dx = top.x - c.x, dy = top.y - c.y, len = std::max(std::sqrt(dx * dx + dy * dy), 1e-3f);
  const float nx = -dy / len * bw * 0.5f, ny = dx / len * bw * 0.5f;
  // The body starts at the top of the ball.
  const float s0 = std::min(rb / len, 1.0f);
  const ImVec2 b0(c.x + dx * s0, c.y + dy * s0);
  const ImVec2 q[4] = {ImVec2(b0.x + nx, b0.y + ny), ImVec2(top.x + nx, top.y + ny), ImVec2(top.x - nx, top.y - ny),
                       ImVec2(b0.x - nx, b0.y - ny)};
  if (outline) {
    dl->AddQuad(q[0], q[1], q[2], q[3], body, 1.5f);
    dl->AddCircle(c, rb, body, 32, 1.5f);
    return;
  }
  dl->AddQuadFilled(q[0], q[1], q[2], q[3], body);
  dl->AddQuad(q[0], q[1], q[2], q[3], colors::lighter(body, 0.35f), 1.0f);
  // Centre of mass of the body.
  const float fc = static_cast<float>(
      std::clamp(com / std::max(std::hypot(p.top_x - p.ball_x, p.top_y - p.ball_y), 1e-9), 0.0, 1.0));
  dl->AddCircleFilled(ImVec2(c.x + dx * fc, c.y + dy * fc), std::max(2.5f, bw * 0.3f), IM_COL32(230, 232, 238, 255));
  dl->AddCircleFilled(c, rb, IM_COL32(196, 92, 70, 255), 32);
  dl->AddCircle(c, rb, IM_COL32(235, 160, 140, 255), 32, 1.5f);
  for (int i = 0; i < 3; ++i) {  // spokes: ψ turns the ball clockwise as it rolls towards +x
    const double a = p.rotation + i * 2.0943951;
    dl->AddLine(
        c, ImVec2(c.x + rb * 0.9f * static_cast<float>(std::sin(a)), c.y - rb * 0.9f * static_cast<float>(std::cos(a))),
        IM_COL32(250, 220, 210, 255), 1.5f);
  }
}

/// Side view of a planar ballbot from trace rows (theta, phi) over the whole canvas.
void draw_ballbot_side(const GuiState& state, const StudioRun& run, ImDrawList* dl, ImVec2 p0, ImVec2 p1, int ith,
                       int iph, const char* plane) {
  const Trace& tr = run.trace;
  const int k = cursor_step(state, tr);
  const double r = parameter_or(run, "ball_radius", 0.1);
  const double com = parameter_or(run, "com_height", 0.5);
  const double body = 2.0 * com;
  WorldBox box;
  for (int j = 0; j < tr.steps(); ++j) {
    box.add(r * (tr.x(ith, j) + tr.x(iph, j)), 0.0);
    if (has_reference(tr)) box.add(r * (tr.x_ref(ith, j) + tr.x_ref(iph, j)), 0.0);
  }
  box.add(box.x_min - 0.25 * body, -0.02);
  box.add(box.x_max + 0.25 * body, r + body + 0.05);
  const float top_text = 2.0f * ImGui::GetFontSize() + 10.0f;
  WorldToScreen v = fit_world(box, ImVec2(p0.x, p0.y + top_text), ImVec2(p1.x, p1.y - 18.0f), 6.0f, 0.5);
  // Ground at the bottom of the canvas (fit_world centres vertically).
  v.centre.y += static_cast<float>((p1.y - 22.0f) - v.at(0.0, 0.0).y);
  ground(dl, v, p0, p1);
  if (has_reference(tr)) ground_reference(dl, v.at(r * (tr.x_ref(ith, k) + tr.x_ref(iph, k)), 0.0), p0.y + top_text);
  if (has_prediction(state, tr, k)) {
    const auto P = tr.predicted_states(k);
    const ImU32 ghost = colors::with_alpha(colors::lighter(colors::series(ith), 0.5f), 120);
    draw_ballbot_robot(dl, v, ballbot_pose(P(ith, tr.horizon), P(iph, tr.horizon), r, body), r, com, ghost, true);
  }
  const BallbotPose pose = ballbot_pose(tr.x(ith, k), tr.x(iph, k), r, body);
  draw_ballbot_robot(dl, v, pose, r, com, kBody, false);
  char l1[160], l2[160];
  std::snprintf(l1, sizeof l1, "t = %.2f s    ball %s= %.3f m", tr.t(k), plane, shown(pose.ball_x, 5e-4));
  std::snprintf(l2, sizeof l2, "lean \xcf\x86 = %.2f\xc2\xb0    ball angle \xce\xb8 = %.1f rad",
                shown(tr.x(iph, k) * kRadToDeg), shown(tr.x(ith, k), 0.05));
  text_lines(dl, ImVec2(p0.x + 8.0f, p0.y + 6.0f), {l1, l2});
}

//-----------------------------------------------------------------------------
// [SECTION] Top and side views of a path
//-----------------------------------------------------------------------------

/// What a path view draws at the robot's position (pixels; the view's scale given).
using MarkerFn = std::function<void(ImDrawList*, const WorldToScreen&, ImVec2, int k)>;

/// One 2D view: reference path (dashed), the run's path (dim after the cursor), the predicted
/// horizon at the cursor (dots), the reference point at the cursor and the robot marker.
void path_view(GuiState& state, const Trace& tr, ImDrawList* dl, ImVec2 p0, ImVec2 p1, const Axis& ax, const Axis& ay,
               const char* title, const char* x_label, const char* y_label, const MarkerFn& marker, ImU32 col) {
  panel_background(dl, p0, p1);
  dl->PushClipRect(p0, p1, true);
  const int k = cursor_step(state, tr);
  WorldBox box;
  for (int j = 0; j < tr.steps(); ++j) {
    box.add(ax.at(tr.x, j), ay.at(tr.x, j));
    if (has_reference(tr)) box.add(ax.at(tr.x_ref, j), ay.at(tr.x_ref, j));
  }
  const float title_h = ImGui::GetFontSize() + 8.0f;
  const WorldToScreen v = fit_world(box, ImVec2(p0.x, p0.y + title_h), p1, 18.0f, 0.4);
  world_grid(dl, v, p0, p1, x_label, y_label);

  std::vector<ImVec2>& px = state.scratch.pixels;
  if (has_reference(tr)) {
    path_pixels(v, tr.x_ref, ax, ay, 0, tr.steps() - 1, px);
    if (px.size() >= 2) dashed_polyline(dl, px.data(), static_cast<int>(px.size()), colors::kReference, 1.2f);
    const ImVec2 r = v.at(ax.at(tr.x_ref, k), ay.at(tr.x_ref, k));
    dl->AddCircle(r, 6.0f, colors::kReference, 16, 1.5f);
    dl->AddLine(ImVec2(r.x - 9.0f, r.y), ImVec2(r.x + 9.0f, r.y), colors::kReference);
    dl->AddLine(ImVec2(r.x, r.y - 9.0f), ImVec2(r.x, r.y + 9.0f), colors::kReference);
  }
  path_pixels(v, tr.x, ax, ay, k, tr.steps() - 1, px);
  if (px.size() >= 2) dl->AddPolyline(px.data(), static_cast<int>(px.size()), colors::with_alpha(col, 70), 0, 1.5f);
  path_pixels(v, tr.x, ax, ay, 0, k, px);
  if (px.size() >= 2) dl->AddPolyline(px.data(), static_cast<int>(px.size()), col, 0, 2.0f);
  if (has_prediction(state, tr, k)) {
    const auto P = tr.predicted_states(k);
    path_pixels(v, P, ax, ay, 0, tr.horizon, px);
    const ImU32 pc = colors::with_alpha(colors::lighter(col, 0.5f), 230);
    if (px.size() >= 2) dl->AddPolyline(px.data(), static_cast<int>(px.size()), pc, 0, 1.2f);
    for (int j = 0; j <= tr.horizon; ++j) dl->AddCircleFilled(v.at(ax.at(P, j), ay.at(P, j)), 2.0f, pc, 8);
  }
  marker(dl, v, v.at(ax.at(tr.x, k), ay.at(tr.x, k)), k);
  dl->AddText(ImVec2(p0.x + 6.0f, p0.y + 4.0f), colors::kAxisText, title);
  dl->PopClipRect();
}

/// Quadrotor seen from above: an X frame with four rotors and the horizontal thrust direction.
MarkerFn quad_top_marker(const Trace& tr) {
  const int iphi = index_of(tr.state_names, "phi"), ith = index_of(tr.state_names, "theta");
  return [&tr, iphi, ith](ImDrawList* dl, const WorldToScreen&, ImVec2 c, int k) {
    constexpr float arm = 11.0f;
    for (int i = 0; i < 4; ++i) {
      const float a = 0.7853982f + 1.5707963f * static_cast<float>(i);
      const ImVec2 e(c.x + arm * std::cos(a), c.y + arm * std::sin(a));
      dl->AddLine(c, e, IM_COL32(225, 228, 235, 255), 2.0f);
      dl->AddCircle(e, 4.5f, IM_COL32(225, 228, 235, 255), 12, 1.2f);
    }
    dl->AddCircleFilled(c, 3.5f, kBody);
    // Tilt: ẍ ≈ g θ, ÿ ≈ −g φ (small angles), drawn as the direction the thrust pushes.
    if (iphi >= 0 && ith >= 0) {
      const double tx = std::sin(tr.x(ith, k)), ty = -std::sin(tr.x(iphi, k));
      const float s = 40.0f / 0.342f;  // 20° tilt = 40 px
      arrow(dl, c, ImVec2(c.x + static_cast<float>(tx * s), c.y - static_cast<float>(ty * s)), colors::series(6), 2.0f);
    }
  };
}

/// Quadrotor seen from the side (x-z): the frame tilted by pitch theta and its thrust.
MarkerFn quad_side_marker(const Trace& tr) {
  const int ith = index_of(tr.state_names, "theta"), iT = index_of(tr.input_names, "T");
  return [&tr, ith, iT](ImDrawList* dl, const WorldToScreen&, ImVec2 c, int k) {
    const double th = ith >= 0 ? tr.x(ith, k) : 0.0;
    const float ux = static_cast<float>(std::sin(th)), uy = -static_cast<float>(std::cos(th));  // body up, screen
    const float bx = -uy, by = ux;                                                              // body right, screen
    constexpr float half = 14.0f;
    const ImVec2 a(c.x - bx * half, c.y - by * half), b(c.x + bx * half, c.y + by * half);
    dl->AddLine(a, b, IM_COL32(225, 228, 235, 255), 3.0f);
    for (const ImVec2& e : {a, b}) {
      const ImVec2 m(e.x + ux * 4.0f, e.y + uy * 4.0f);
      dl->AddLine(e, m, IM_COL32(225, 228, 235, 255), 1.5f);
      dl->AddLine(ImVec2(m.x - bx * 6.0f, m.y - by * 6.0f), ImVec2(m.x + bx * 6.0f, m.y + by * 6.0f), kSpoke, 2.0f);
    }
    dl->AddCircleFilled(c, 3.5f, kBody);
    if (iT >= 0 && tr.nu > iT) {  // thrust along body up, 9.81 m/s² = 28 px
      const float len = static_cast<float>(std::clamp(tr.u(iT, k) / 9.81, 0.0, 2.0) * 28.0);
      arrow(dl, c, ImVec2(c.x + ux * len, c.y + uy * len), colors::series(tr.nx + iT), 2.0f);
    }
  };
}

/// Ground vehicle seen from above: a triangle pointing along the heading (counter-clockwise from +x).
MarkerFn heading_marker(const Trace& tr, int ih) {
  return [&tr, ih](ImDrawList* dl, const WorldToScreen&, ImVec2 c, int k) {
    const double h = ih >= 0 ? tr.x(ih, k) : 0.0;
    const float fx = static_cast<float>(std::cos(h)), fy = -static_cast<float>(std::sin(h));
    const float lx = -fy, ly = fx;
    const ImVec2 nose(c.x + fx * 14.0f, c.y + fy * 14.0f);
    const ImVec2 l(c.x - fx * 8.0f + lx * 8.0f, c.y - fy * 8.0f + ly * 8.0f),
        r(c.x - fx * 8.0f - lx * 8.0f, c.y - fy * 8.0f - ly * 8.0f);
    dl->AddTriangleFilled(nose, l, r, kBody);
    dl->AddTriangle(nose, l, r, IM_COL32(225, 228, 235, 255), 1.5f);
    arrow(dl, c, ImVec2(c.x + fx * 26.0f, c.y + fy * 26.0f), colors::series(6), 1.5f);
  };
}

MarkerFn dot_marker() {
  return [](ImDrawList* dl, const WorldToScreen&, ImVec2 c, int) {
    dl->AddCircleFilled(c, 5.0f, kBody);
    dl->AddCircle(c, 5.0f, IM_COL32(225, 228, 235, 255), 16, 1.5f);
  };
}

void draw_aerial(GuiState& state, const StudioRun& run, const Canvas& cv) {
  const Trace& tr = run.trace;
  const Axis x{index_of(tr.state_names, "x")}, y{index_of(tr.state_names, "y")}, z{index_of(tr.state_names, "z")};
  const CanvasSplit s = split_canvas(cv.p0, cv.p1, 6.0f);
  const int k = cursor_step(state, tr);
  char title[160];
  std::snprintf(title, sizeof title, "top (x-y)   t = %.2f s", tr.t(k));
  path_view(state, tr, cv.dl, s.a0, s.a1, x, y, title, "x [m]", "y [m]", quad_top_marker(tr), colors::series(0));
  std::snprintf(title, sizeof title, "side (x-z)   x = %.2f  y = %.2f  z = %.2f m", shown(tr.x(x.a, k)),
                shown(tr.x(y.a, k)), shown(tr.x(z.a, k)));
  path_view(state, tr, cv.dl, s.b0, s.b1, x, z, title, "x [m]", "z [m]", quad_side_marker(tr), colors::series(2));
}

void draw_ground_vehicle(GuiState& state, const StudioRun& run, const Canvas& cv, bool heading) {
  const Trace& tr = run.trace;
  const Axis x{index_of(tr.state_names, "x")}, y{index_of(tr.state_names, "y")};
  const int ih = heading ? index_of(tr.state_names, "theta") : -1;
  const int k = cursor_step(state, tr);
  char title[160];
  if (ih >= 0)
    std::snprintf(title, sizeof title, "top (x-y)   t = %.2f s   heading %.1f\xc2\xb0", tr.t(k),
                  tr.x(ih, k) * kRadToDeg);
  else
    std::snprintf(title, sizeof title, "top (x-y)   t = %.2f s", tr.t(k));
  path_view(state, tr, cv.dl, cv.p0, cv.p1, x, y, title, "x [m]", "y [m]",
            ih >= 0 ? heading_marker(tr, ih) : dot_marker(), colors::series(0));
}

void draw_ballbot3d(GuiState& state, const StudioRun& run, const Canvas& cv) {
  const Trace& tr = run.trace;
  const double r = parameter_or(run, "ball_radius", 0.1);
  const int tx = index_of(tr.state_names, "theta_x"), px = index_of(tr.state_names, "phi_x");
  const int ty = index_of(tr.state_names, "theta_y"), py = index_of(tr.state_names, "phi_y");
  const Axis ax{tx, px, r}, ay{ty, py, r};
  const CanvasSplit s = split_canvas(cv.p0, cv.p1, 6.0f);
  const int k = cursor_step(state, tr);
  char title[160];
  std::snprintf(title, sizeof title, "ball path (top)   t = %.2f s", tr.t(k));
  const double body = 2.0 * parameter_or(run, "com_height", 0.5);
  const MarkerFn ball = [&tr, r, body, px, py](ImDrawList* dl, const WorldToScreen& v, ImVec2 c, int kk) {
    // The body's top seen from above: leans (phi_x, phi_y) project to L (sin phi_x, sin phi_y).
    const ImVec2 top(c.x + static_cast<float>(body * std::sin(tr.x(px, kk)) * v.scale),
                     c.y - static_cast<float>(body * std::sin(tr.x(py, kk)) * v.scale));
    const float rb = std::max(static_cast<float>(r * v.scale), 4.0f);
    dl->AddCircleFilled(c, rb, IM_COL32(196, 92, 70, 255), 24);
    dl->AddLine(c, top, IM_COL32(225, 228, 235, 255), 3.0f);
    dl->AddCircleFilled(top, 3.0f, kBody);
  };
  path_view(state, tr, cv.dl, s.a0, s.a1, ax, ay, title, "x [m]", "y [m]", ball, colors::series(0));
  panel_background(cv.dl, s.b0, s.b1);
  cv.dl->PushClipRect(s.b0, s.b1, true);
  draw_ballbot_side(state, run, cv.dl, s.b0, s.b1, tx, px, "x ");
  cv.dl->PopClipRect();
}

//-----------------------------------------------------------------------------
// [SECTION] State bars
//-----------------------------------------------------------------------------

/// Each state at the cursor as a bar between its bounds (or the run's extremes), with the reference.
void draw_state_bars(const GuiState& state, const StudioRun& run, const Canvas& cv) {
  const Trace& tr = run.trace;
  const MpcProblem& pb = run.scenario.problem;
  const int k = cursor_step(state, tr);
  ImDrawList* dl = cv.dl;
  panel_background(dl, cv.p0, cv.p1);
  char buf[160];
  std::snprintf(buf, sizeof buf, "t = %.2f s  (no drawing for this model: state at the cursor)", tr.t(k));
  dl->AddText(ImVec2(cv.p0.x + 8.0f, cv.p0.y + 6.0f), colors::kAxisText, buf);
  const float row = std::clamp((cv.p1.y - cv.p0.y - 34.0f) / static_cast<float>(std::max(tr.nx, 1)), 12.0f, 26.0f);
  const float x0 = cv.p0.x + 96.0f, x1 = cv.p1.x - 70.0f;
  for (int i = 0; i < tr.nx; ++i) {
    const float y = cv.p0.y + 28.0f + row * static_cast<float>(i);
    if (y + row > cv.p1.y) break;
    double lo = i < pb.x_min.size() && std::abs(pb.x_min(i)) < 1e19 ? pb.x_min(i) : tr.x.row(i).minCoeff();
    double hi = i < pb.x_max.size() && std::abs(pb.x_max(i)) < 1e19 ? pb.x_max(i) : tr.x.row(i).maxCoeff();
    pad_range(lo, hi);
    const auto px = [&](double val) {
      return x0 + static_cast<float>(std::clamp((val - lo) / (hi - lo), 0.0, 1.0)) * (x1 - x0);
    };
    dl->AddText(ImVec2(cv.p0.x + 8.0f, y), colors::kAxisText,
                i < static_cast<int>(tr.state_names.size()) ? tr.state_names[i].c_str() : "x");
    dl->AddRectFilled(ImVec2(x0, y + 3.0f), ImVec2(x1, y + row - 5.0f), colors::kGrid);
    const float zero = px(std::clamp(0.0, lo, hi)), val = px(tr.x(i, k));
    dl->AddRectFilled(ImVec2(std::min(zero, val), y + 3.0f), ImVec2(std::max(zero, val) + 1.0f, y + row - 5.0f),
                      colors::series(i));
    if (has_reference(tr)) {
      const float r = px(tr.x_ref(i, k));
      dl->AddLine(ImVec2(r, y), ImVec2(r, y + row - 2.0f), colors::kReference, 2.0f);
    }
    std::snprintf(buf, sizeof buf, "%.4g", tr.x(i, k));
    dl->AddText(ImVec2(x1 + 6.0f, y), colors::kAxisText, buf);
  }
}

}  // namespace

//-----------------------------------------------------------------------------
// [SECTION] Panel
//-----------------------------------------------------------------------------

void draw_robot_panel(GuiState& state, const StudioRun* run, const PanelRect& rect) {
  place_panel(rect);
  if (!ImGui::Begin("Robot", nullptr, kPanelFlags)) {
    ImGui::End();
    return;
  }
  if (run == nullptr || run->trace.steps() == 0) {
    ImGui::TextDisabled(run_pending(state) ? "Simulating..." : "No run yet.");
    ImGui::End();
    return;
  }
  const Trace& tr = run->trace;
  const std::string model = run->scenario.robot != nullptr ? run->scenario.robot->name : run->scenario.model;
  const RobotViewKind kind = select_robot_view(model, tr.state_names);
  const Canvas cv = begin_canvas("##robot_canvas");
  switch (kind) {
    case RobotViewKind::cart_pole:
      panel_background(cv.dl, cv.p0, cv.p1);
      cv.dl->PushClipRect(cv.p0, cv.p1, true);
      draw_cart_pole(state, *run, cv);
      cv.dl->PopClipRect();
      break;
    case RobotViewKind::ballbot:
      panel_background(cv.dl, cv.p0, cv.p1);
      cv.dl->PushClipRect(cv.p0, cv.p1, true);
      draw_ballbot_side(state, *run, cv.dl, cv.p0, cv.p1, index_of(tr.state_names, "theta"),
                        index_of(tr.state_names, "phi"), "");
      cv.dl->PopClipRect();
      break;
    case RobotViewKind::ballbot3d:
      draw_ballbot3d(state, *run, cv);
      break;
    case RobotViewKind::aerial:
      draw_aerial(state, *run, cv);
      break;
    case RobotViewKind::ground:
      draw_ground_vehicle(state, *run, cv, true);
      break;
    case RobotViewKind::path2d:
      draw_ground_vehicle(state, *run, cv, false);
      break;
    case RobotViewKind::state_bars:
      draw_state_bars(state, *run, cv);
      break;
  }
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("%s of %s at the cursor (move it in the plots or play)", to_string(kind), model.c_str());
  ImGui::End();
}

}  // namespace mpc::gui
