#pragma once
// Line plots drawn on ImGui's draw list (ImPlot is not packaged here). The protocol follows
// ImPlot's: begin_plot() lays out a frame, axes, grid and ticks; the series calls draw into
// its clipped data area; end_plot() draws the legend. Series read Eigen storage in place
// (StridedSpan) and are thinned to at most two points per pixel column before drawing, so
// one plot stays far below the 65,536 vertices a 16-bit-index draw list can address.
#include <imgui.h>
#include <imgui_internal.h>

#include <string>
#include <vector>

namespace mpc::gui {

/// Element i is data[i * stride]: row r of a column-major nx x steps matrix is
/// {&X(r, 0), steps, nx}.
struct StridedSpan {
  const double* data = nullptr;
  int count = 0;
  int stride = 1;
  double operator[](int i) const { return data[static_cast<long>(i) * stride]; }
};

struct PlotPoint {
  double x = 0.0, y = 0.0;
};

/// Min/max decimation: splits [x_min, x_max] into `columns` equal columns and keeps, per
/// column, the samples holding the column's minimum and maximum y (in their original order;
/// one point when they coincide). Samples left of x_min / right of x_max are reduced to the
/// one nearest the range so the line still reaches the edge. x must be non-decreasing.
/// Output has at most 2 * columns + 2 points. Reuses `out`'s capacity.
void decimate_min_max(StridedSpan x, StridedSpan y, double x_min, double x_max, int columns,
                      std::vector<PlotPoint>& out);

/// Buffers reused from frame to frame by every plot.
struct PlotScratch {
  std::vector<PlotPoint> points;
  std::vector<ImVec2> pixels;
  std::vector<double> times;  ///< e.g. the time stamps of a predicted horizon
};

/// Axis ranges and labels of one plot.
struct PlotAxes {
  double x_min = 0.0, x_max = 1.0;
  double y_min = 0.0, y_max = 1.0;
  std::string title;    ///< drawn top-left inside the frame
  std::string y_label;  ///< unit, drawn above the y tick labels
  std::string x_label;  ///< drawn under the x ticks when x_tick_labels is set
  bool x_tick_labels = true;
};

/// Nice tick positions (steps of 1, 2 or 5 × 10^k) covering [lo, hi] with about `target` ticks.
std::vector<double> nice_ticks(double lo, double hi, int target);

/// Grows [lo, hi] by `pad` of its span on each side; an empty or degenerate range becomes
/// a small one around its value.
void pad_range(double& lo, double& hi, double pad = 0.06);

struct LegendEntry {
  std::string label;
  ImU32 color = 0;
  bool dashed = false;
  bool marker = false;
};

/// One plot being drawn; valid between begin_plot() and end_plot().
class Plot {
 public:
  /// Pixel position of a data point.
  ImVec2 to_pixel(double x, double y) const;
  /// Data x at a pixel column.
  double x_at(float px) const;
  const ImRect& area() const { return area_; }
  ImDrawList* draw_list() const { return dl_; }
  /// True while the left mouse button is held on the data area (click-drag).
  bool dragging() const { return dragging_; }
  bool hovered() const { return hovered_; }

  /// Polyline of (x_i, y_i), min/max-decimated to the pixel width.
  void line(const char* label, StridedSpan x, StridedSpan y, ImU32 color, float thickness, PlotScratch& s,
            bool dashed = false);
  /// Zero-order hold steps: y_i over [x_i, x_i + width) (no decimation: for short series).
  void stairs(const char* label, StridedSpan x, StridedSpan y, double width, ImU32 color, float thickness,
              PlotScratch& s);
  /// Dots at each (x_i, y_i) (no decimation: for short series).
  void markers(StridedSpan x, StridedSpan y, ImU32 color, float radius);
  /// Horizontal line across the plot at y (skipped when outside the y range or not finite).
  void hline(const char* label, double y, ImU32 color, float thickness, bool dashed);
  /// Vertical line at x.
  void vline(double x, ImU32 color, float thickness);
  /// Filled band over [x0, x1].
  void shade_x(double x0, double x1, ImU32 color);
  /// Adds a legend entry without drawing anything.
  void legend_entry(const char* label, ImU32 color, bool dashed = false, bool marker = false);

 private:
  friend bool begin_plot(Plot&, const char*, ImVec2, const PlotAxes&);
  friend void end_plot(Plot&);
  void polyline(const ImVec2* pts, int count, ImU32 color, float thickness, bool dashed);
  void add_legend(const char* label, ImU32 color, bool dashed, bool marker);

  ImDrawList* dl_ = nullptr;
  ImRect frame_, area_;
  PlotAxes axes_;
  bool hovered_ = false, dragging_ = false;
  std::vector<LegendEntry> legend_;
};

/// Lays out a plot of `size` at the cursor of the current window (an invisible button, so
/// click-drag is reported) and draws frame, grid, ticks and labels. Always returns true
/// (kept for the ImPlot-like `if (begin_plot(...)) { ...; end_plot(); }` shape).
bool begin_plot(Plot& plot, const char* id, ImVec2 size, const PlotAxes& axes);
/// Pops the clip rectangle and draws the legend (top-right).
void end_plot(Plot& plot);

/// Colors shared by every plot.
namespace colors {
ImU32 series(int i);              ///< distinct hue per state/input
ImU32 lighter(ImU32 c, float t);  ///< blend towards white by t, keep alpha
ImU32 with_alpha(ImU32 c, int alpha);
inline constexpr ImU32 kReference = IM_COL32(225, 225, 225, 210);
inline constexpr ImU32 kBound = IM_COL32(235, 87, 87, 255);
inline constexpr ImU32 kCursor = IM_COL32(255, 206, 84, 255);
inline constexpr ImU32 kHorizon = IM_COL32(255, 206, 84, 22);
inline constexpr ImU32 kPlotBg = IM_COL32(22, 24, 29, 255);
inline constexpr ImU32 kGrid = IM_COL32(255, 255, 255, 22);
inline constexpr ImU32 kAxisText = IM_COL32(170, 176, 188, 255);
inline constexpr ImU32 kFrame = IM_COL32(70, 76, 88, 255);
}  // namespace colors

}  // namespace mpc::gui
