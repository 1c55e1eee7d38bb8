// Plot helpers on ImGui's draw list.
//
// [SECTION] Decimation
// [SECTION] Ticks and ranges
// [SECTION] Colors
// [SECTION] Plot frame (begin/end, axes, legend)
// [SECTION] Series
#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mpc::gui {

//-----------------------------------------------------------------------------
// [SECTION] Decimation
//-----------------------------------------------------------------------------

void decimate_min_max(StridedSpan x, StridedSpan y, double x_min, double x_max, int columns,
                      std::vector<PlotPoint>& out) {
  out.clear();
  const int n = std::min(x.count, y.count);
  if (n <= 0) return;
  columns = std::max(columns, 1);
  const double span = x_max - x_min;
  const double scale = span > 0 ? columns / span : 0.0;
  auto column_of = [&](double xv) { return std::min(static_cast<int>((xv - x_min) * scale), columns - 1); };

  int i = 0;
  while (i < n && x[i] < x_min) ++i;
  if (i > 0 && std::isfinite(y[i - 1])) out.push_back({x[i - 1], y[i - 1]});
  while (i < n && x[i] <= x_max) {
    if (!std::isfinite(y[i])) {
      ++i;
      continue;
    }
    const int c = column_of(x[i]);
    const int first = i;
    int lo = i, hi = i, kept = 0;
    for (; i < n && x[i] <= x_max && column_of(x[i]) == c; ++i) {
      const double v = y[i];
      if (!std::isfinite(v)) continue;
      ++kept;
      if (v < y[lo]) lo = i;
      if (v > y[hi]) hi = i;
    }
    if (kept <= 2) {
      for (int j = first; j < i; ++j)
        if (std::isfinite(y[j])) out.push_back({x[j], y[j]});
    } else if (lo == hi) {
      out.push_back({x[lo], y[lo]});
    } else {
      const int a = std::min(lo, hi), b = std::max(lo, hi);
      out.push_back({x[a], y[a]});
      out.push_back({x[b], y[b]});
    }
  }
  if (i < n && std::isfinite(y[i])) out.push_back({x[i], y[i]});
}

//-----------------------------------------------------------------------------
// [SECTION] Ticks and ranges
//-----------------------------------------------------------------------------

namespace {

double tick_step(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(target, 1);
  if (!(raw > 0) || !std::isfinite(raw)) return 1.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double nice = norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0;
  return nice * mag;
}

/// Tick label with as many decimals as the step needs.
void format_tick(char* buf, std::size_t size, double v, double step) {
  const double a = std::max(std::abs(v), step);
  if (a >= 1e5 || a < 1e-3) {
    std::snprintf(buf, size, "%.2g", v);
    return;
  }
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 6);
  std::snprintf(buf, size, "%.*f", decimals, v);
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
  // A coarse step can leave a single tick in the range: refine until there are at least 3.
  for (int t = std::max(target, 1); t <= 64 * std::max(target, 1); t *= 2) {
    ticks.clear();
    const double step = tick_step(lo, hi, t);
    for (int i = 0; i <= 64; ++i) {
      const double v = (std::ceil(lo / step) + i) * step;
      if (v > hi + 1e-9 * step) break;
      ticks.push_back(std::abs(v) < 1e-9 * step ? 0.0 : v);
    }
    if (ticks.size() >= 3) break;
  }
  return ticks;
}

void pad_range(double& lo, double& hi, double pad) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    lo = -1.0;
    hi = 1.0;
    return;
  }
  const double span = hi - lo;
  const double scale = std::max({std::abs(lo), std::abs(hi), 1e-9});
  if (span <= 1e-9 * scale) {
    const double half = std::max(0.1 * scale, 1e-3);
    lo -= half;
    hi += half;
    return;
  }
  lo -= pad * span;
  hi += pad * span;
}

//-----------------------------------------------------------------------------
// [SECTION] Colors
//-----------------------------------------------------------------------------

namespace colors {

ImU32 series(int i) {
  static constexpr ImU32 kPalette[] = {
      IM_COL32(77, 158, 240, 255),   // blue
      IM_COL32(245, 160, 66, 255),   // orange
      IM_COL32(92, 204, 140, 255),   // green
      IM_COL32(226, 110, 185, 255),  // magenta
      IM_COL32(168, 140, 245, 255),  // purple
      IM_COL32(80, 205, 214, 255),   // teal
      IM_COL32(230, 215, 90, 255),   // yellow
      IM_COL32(240, 120, 100, 255),  // coral
  };
  constexpr int n = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));
  return kPalette[((i % n) + n) % n];
}

ImU32 lighter(ImU32 c, float t) {
  ImVec4 v = ImGui::ColorConvertU32ToFloat4(c);
  v.x += (1.0f - v.x) * t;
  v.y += (1.0f - v.y) * t;
  v.z += (1.0f - v.z) * t;
  return ImGui::ColorConvertFloat4ToU32(v);
}

ImU32 with_alpha(ImU32 c, int alpha) {
  return (c & ~IM_COL32_A_MASK) | (static_cast<ImU32>(std::clamp(alpha, 0, 255)) << IM_COL32_A_SHIFT);
}

}  // namespace colors

//-----------------------------------------------------------------------------
// [SECTION] Plot frame (begin/end, axes, legend)
//-----------------------------------------------------------------------------

namespace {
constexpr float kLeftMargin = 62.0f;
constexpr float kRightMargin = 10.0f;
constexpr float kHeaderHeight = 22.0f;
constexpr float kTickLabelHeight = 18.0f;
constexpr float kDash = 7.0f, kGap = 5.0f;
}  // namespace

ImVec2 Plot::to_pixel(double x, double y) const {
  const double sx = (x - axes_.x_min) / (axes_.x_max - axes_.x_min);
  const double sy = (y - axes_.y_min) / (axes_.y_max - axes_.y_min);
  const double px = area_.Min.x + sx * area_.GetWidth();
  const double py = area_.Max.y - sy * area_.GetHeight();
  // Far-off values (e.g. 1e20 bounds) would overflow float; the clip rectangle hides them.
  constexpr double lim = 1e5;
  return {static_cast<float>(std::clamp(px, -lim, lim)), static_cast<float>(std::clamp(py, -lim, lim))};
}

double Plot::x_at(float px) const {
  const double s = (px - area_.Min.x) / std::max(area_.GetWidth(), 1.0f);
  return axes_.x_min + s * (axes_.x_max - axes_.x_min);
}

bool begin_plot(Plot& plot, const char* id, ImVec2 size, const PlotAxes& axes) {
  plot.axes_ = axes;
  if (!(plot.axes_.x_max > plot.axes_.x_min)) plot.axes_.x_max = plot.axes_.x_min + 1.0;
  if (!(plot.axes_.y_max > plot.axes_.y_min)) pad_range(plot.axes_.y_min, plot.axes_.y_max);
  plot.legend_.clear();
  plot.dl_ = ImGui::GetWindowDrawList();

  size.x = std::max(size.x, 80.0f);
  size.y = std::max(size.y, 60.0f);
  const ImVec2 pos = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton(id, size);
  plot.hovered_ = ImGui::IsItemHovered();
  plot.dragging_ = ImGui::IsItemActive() && ImGui::IsMouseDown(ImGuiMouseButton_Left);

  const float bottom = axes.x_tick_labels ? kTickLabelHeight + (axes.x_label.empty() ? 0.0f : 16.0f) : 4.0f;
  plot.frame_ = ImRect(pos, ImVec2(pos.x + size.x, pos.y + size.y));
  plot.area_ = ImRect(ImVec2(pos.x + kLeftMargin, pos.y + kHeaderHeight),
                      ImVec2(pos.x + size.x - kRightMargin, pos.y + size.y - bottom));
  ImDrawList* dl = plot.dl_;
  const ImRect& a = plot.area_;
  const PlotAxes& ax = plot.axes_;
  dl->AddRectFilled(a.Min, a.Max, colors::kPlotBg);

  char buf[48];
  const float font = ImGui::GetFontSize();
  // Y grid and tick labels.
  const int y_target = std::max(2, static_cast<int>(a.GetHeight() / 38.0f));
  const std::vector<double> yt = nice_ticks(ax.y_min, ax.y_max, y_target);
  const double y_step = yt.size() > 1 ? yt[1] - yt[0] : ax.y_max - ax.y_min;
  for (double v : yt) {
    const float py = plot.to_pixel(ax.x_min, v).y;
    dl->AddLine(ImVec2(a.Min.x, py), ImVec2(a.Max.x, py), v == 0.0 ? IM_COL32(255, 255, 255, 50) : colors::kGrid);
    format_tick(buf, sizeof buf, v, y_step);
    const ImVec2 ts = ImGui::CalcTextSize(buf);
    dl->AddText(ImVec2(a.Min.x - ts.x - 6.0f, py - font * 0.5f), colors::kAxisText, buf);
  }
  // X grid and tick labels.
  const int x_target = std::max(2, static_cast<int>(a.GetWidth() / 90.0f));
  const std::vector<double> xt = nice_ticks(ax.x_min, ax.x_max, x_target);
  const double x_step = xt.size() > 1 ? xt[1] - xt[0] : ax.x_max - ax.x_min;
  for (double v : xt) {
    const float px = plot.to_pixel(v, ax.y_min).x;
    dl->AddLine(ImVec2(px, a.Min.y), ImVec2(px, a.Max.y), colors::kGrid);
    if (ax.x_tick_labels) {
      format_tick(buf, sizeof buf, v, x_step);
      const ImVec2 ts = ImGui::CalcTextSize(buf);
      dl->AddLine(ImVec2(px, a.Max.y), ImVec2(px, a.Max.y + 4.0f), colors::kFrame);
      dl->AddText(ImVec2(px - ts.x * 0.5f, a.Max.y + 4.0f), colors::kAxisText, buf);
    }
  }
  if (ax.x_tick_labels && !ax.x_label.empty()) {
    const ImVec2 ts = ImGui::CalcTextSize(ax.x_label.c_str());
    dl->AddText(ImVec2((a.Min.x + a.Max.x - ts.x) * 0.5f, a.Max.y + kTickLabelHeight + 1.0f), colors::kAxisText,
                ax.x_label.c_str());
  }
  dl->AddRect(a.Min, a.Max, colors::kFrame);
  // Title and unit in the header row.
  const ImVec2 title_pos(a.Min.x, pos.y + (kHeaderHeight - font) * 0.5f - 1.0f);
  dl->AddText(title_pos, ImGui::GetColorU32(ImGuiCol_Text), ax.title.c_str());
  if (!ax.y_label.empty()) {
    const float w = ImGui::CalcTextSize(ax.title.c_str()).x;
    dl->AddText(ImVec2(title_pos.x + w + 6.0f, title_pos.y), colors::kAxisText, ax.y_label.c_str());
  }
  dl->PushClipRect(a.Min, a.Max, true);
  return true;
}

void end_plot(Plot& plot) {
  ImDrawList* dl = plot.dl_;
  dl->PopClipRect();
  // Legend: one row, right-aligned in the header, so it never hides data.
  const float font = ImGui::GetFontSize();
  constexpr float kSample = 20.0f, kSpacing = 14.0f;
  float width = 0.0f;
  for (const LegendEntry& e : plot.legend_) width += kSample + 5.0f + ImGui::CalcTextSize(e.label.c_str()).x + kSpacing;
  float x = plot.area_.Max.x - width + kSpacing;
  const float y = plot.frame_.Min.y + (kHeaderHeight - font) * 0.5f - 1.0f;
  const float cy = y + font * 0.5f + 1.0f;
  for (const LegendEntry& e : plot.legend_) {
    if (e.dashed) {
      dl->AddLine(ImVec2(x, cy), ImVec2(x + 8.0f, cy), e.color, 2.0f);
      dl->AddLine(ImVec2(x + 12.0f, cy), ImVec2(x + kSample, cy), e.color, 2.0f);
    } else {
      dl->AddLine(ImVec2(x, cy), ImVec2(x + kSample, cy), e.color, 2.0f);
    }
    if (e.marker) dl->AddCircleFilled(ImVec2(x + kSample * 0.5f, cy), 3.0f, e.color);
    x += kSample + 5.0f;
    dl->AddText(ImVec2(x, y), colors::kAxisText, e.label.c_str());
    x += ImGui::CalcTextSize(e.label.c_str()).x + kSpacing;
  }
  plot.dl_ = nullptr;
}

void Plot::add_legend(const char* label, ImU32 color, bool dashed, bool marker) {
  if (label == nullptr || label[0] == '\0') return;
  for (const LegendEntry& e : legend_)
    if (e.label == label) return;
  legend_.push_back({label, color, dashed, marker});
}

void Plot::legend_entry(const char* label, ImU32 color, bool dashed, bool marker) {
  add_legend(label, color, dashed, marker);
}

//-----------------------------------------------------------------------------
// [SECTION] Series
//-----------------------------------------------------------------------------

void Plot::polyline(const ImVec2* pts, int count, ImU32 color, float thickness, bool dashed) {
  if (count < 2) return;
  if (!dashed) {
    dl_->AddPolyline(pts, count, color, ImDrawFlags_None, thickness);
    return;
  }
  // Dashes follow the curve: walk the polyline by arc length, stroking the "on" pieces.
  bool on = true;
  float left = kDash;  // length left in the current dash or gap
  dl_->PathClear();
  dl_->PathLineTo(pts[0]);
  for (int i = 1; i < count; ++i) {
    ImVec2 p = pts[i - 1];
    const ImVec2 q = pts[i];
    float seg = std::sqrt((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y));
    while (seg > left) {
      const float t = left / seg;
      p = ImVec2(p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t);
      seg -= left;
      if (on) {
        dl_->PathLineTo(p);
        dl_->PathStroke(color, ImDrawFlags_None, thickness);
      } else {
        dl_->PathLineTo(p);
      }
      on = !on;
      left = on ? kDash : kGap;
    }
    left -= seg;
    if (on) dl_->PathLineTo(q);  // during a gap the path stays empty
  }
  if (on) dl_->PathStroke(color, ImDrawFlags_None, thickness);
  dl_->PathClear();
}

void Plot::line(const char* label, StridedSpan x, StridedSpan y, ImU32 color, float thickness, PlotScratch& s,
                bool dashed) {
  add_legend(label, color, dashed, false);
  decimate_min_max(x, y, axes_.x_min, axes_.x_max, std::max(1, static_cast<int>(area_.GetWidth())), s.points);
  s.pixels.clear();
  for (const PlotPoint& p : s.points) s.pixels.push_back(to_pixel(p.x, p.y));
  polyline(s.pixels.data(), static_cast<int>(s.pixels.size()), color, thickness, dashed);
}

void Plot::stairs(const char* label, StridedSpan x, StridedSpan y, double width, ImU32 color, float thickness,
                  PlotScratch& s) {
  add_legend(label, color, false, false);
  s.pixels.clear();
  const int n = std::min(x.count, y.count);
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(y[i])) continue;
    s.pixels.push_back(to_pixel(x[i], y[i]));
    s.pixels.push_back(to_pixel(x[i] + width, y[i]));
  }
  polyline(s.pixels.data(), static_cast<int>(s.pixels.size()), color, thickness, false);
}

void Plot::markers(StridedSpan x, StridedSpan y, ImU32 color, float radius) {
  const int n = std::min(x.count, y.count);
  for (int i = 0; i < n; ++i)
    if (std::isfinite(y[i])) dl_->AddCircleFilled(to_pixel(x[i], y[i]), radius, color, 8);
}

void Plot::hline(const char* label, double y, ImU32 color, float thickness, bool dashed) {
  if (!std::isfinite(y) || y < axes_.y_min || y > axes_.y_max) return;
  add_legend(label, color, dashed, false);
  const float py = to_pixel(axes_.x_min, y).y;
  const ImVec2 pts[2] = {ImVec2(area_.Min.x, py), ImVec2(area_.Max.x, py)};
  polyline(pts, 2, color, thickness, dashed);
}

void Plot::vline(double x, ImU32 color, float thickness) {
  if (!std::isfinite(x)) return;
  const float px = to_pixel(x, axes_.y_min).x;
  dl_->AddLine(ImVec2(px, area_.Min.y), ImVec2(px, area_.Max.y), color, thickness);
}

void Plot::shade_x(double x0, double x1, ImU32 color) {
  const float a = to_pixel(x0, axes_.y_min).x, b = to_pixel(x1, axes_.y_min).x;
  dl_->AddRectFilled(ImVec2(std::min(a, b), area_.Min.y), ImVec2(std::max(a, b), area_.Max.y), color);
}

}  // namespace mpc::gui
