// Robot view selection and drawing geometry (no ImGui calls).
#include "robot_view.hpp"

#include <algorithm>
#include <cmath>

namespace mpc::gui {

const char* to_string(RobotViewKind kind) {
  switch (kind) {
    case RobotViewKind::cart_pole:
      return "cart-pole side view";
    case RobotViewKind::ballbot:
      return "ballbot side view";
    case RobotViewKind::ballbot3d:
      return "ballbot top and side views";
    case RobotViewKind::aerial:
      return "top and side views";
    case RobotViewKind::ground:
      return "top view with heading";
    case RobotViewKind::path2d:
      return "top view";
    case RobotViewKind::state_bars:
      break;
  }
  return "state bars";
}

int index_of(const std::vector<std::string>& names, std::string_view name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

RobotViewKind select_robot_view(std::string_view model, const std::vector<std::string>& s) {
  const auto has = [&](std::initializer_list<std::string_view> names) {
    return std::all_of(names.begin(), names.end(), [&](std::string_view n) { return index_of(s, n) >= 0; });
  };
  // By name, when the states the drawing reads are there.
  if (model == "tumbller" && has({"x", "theta"})) return RobotViewKind::cart_pole;
  if (model == "ballbot" && has({"theta", "phi"})) return RobotViewKind::ballbot;
  if (model == "ballbot3d" && has({"theta_x", "phi_x", "theta_y", "phi_y"})) return RobotViewKind::ballbot3d;
  if (model == "quadrotor" && has({"x", "y", "z"})) return RobotViewKind::aerial;
  if (model == "diffdrive" && has({"x", "y", "theta"})) return RobotViewKind::ground;
  // By state names.
  if (has({"theta_x", "phi_x", "theta_y", "phi_y"})) return RobotViewKind::ballbot3d;
  if (has({"x", "y", "z"})) return RobotViewKind::aerial;
  if (has({"x", "y", "theta"})) return RobotViewKind::ground;
  if (has({"x", "y"})) return RobotViewKind::path2d;
  if (has({"x", "x_dot", "theta", "theta_dot"})) return RobotViewKind::cart_pole;
  if (has({"theta", "phi"})) return RobotViewKind::ballbot;
  return RobotViewKind::state_bars;
}

void WorldBox::add(double x, double y) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  x_min = std::min(x_min, x);
  x_max = std::max(x_max, x);
  y_min = std::min(y_min, y);
  y_max = std::max(y_max, y);
}

WorldToScreen fit_world(const WorldBox& box, ImVec2 p0, ImVec2 p1, float margin, double min_span) {
  WorldToScreen v;
  double x0 = box.empty() ? -0.5 * min_span : box.x_min, x1 = box.empty() ? 0.5 * min_span : box.x_max;
  double y0 = box.empty() ? -0.5 * min_span : box.y_min, y1 = box.empty() ? 0.5 * min_span : box.y_max;
  const double span = std::max(min_span, 1e-9);
  if (x1 - x0 < span) {
    const double c = 0.5 * (x0 + x1);
    x0 = c - 0.5 * span;
    x1 = c + 0.5 * span;
  }
  if (y1 - y0 < span) {
    const double c = 0.5 * (y0 + y1);
    y0 = c - 0.5 * span;
    y1 = c + 0.5 * span;
  }
  const double w = std::max(static_cast<double>(p1.x - p0.x) - 2.0 * margin, 1.0);
  const double h = std::max(static_cast<double>(p1.y - p0.y) - 2.0 * margin, 1.0);
  v.scale = std::min(w / (x1 - x0), h / (y1 - y0));
  v.cx = 0.5 * (x0 + x1);
  v.cy = 0.5 * (y0 + y1);
  v.centre = ImVec2(0.5f * (p0.x + p1.x), 0.5f * (p0.y + p1.y));
  return v;
}

BallbotPose ballbot_pose(double theta, double phi, double radius, double body_length) {
  BallbotPose p;
  p.rotation = theta + phi;
  p.ball_x = radius * p.rotation;
  p.ball_y = radius;
  p.top_x = p.ball_x + body_length * std::sin(phi);
  p.top_y = p.ball_y + body_length * std::cos(phi);
  return p;
}

CanvasSplit split_canvas(ImVec2 p0, ImVec2 p1, float gap) {
  CanvasSplit s;
  const float w = p1.x - p0.x, h = p1.y - p0.y;
  if (w > 1.6f * h) {
    const float mid = p0.x + 0.5f * w;
    s.a0 = p0;
    s.a1 = ImVec2(mid - 0.5f * gap, p1.y);
    s.b0 = ImVec2(mid + 0.5f * gap, p0.y);
    s.b1 = p1;
  } else {
    const float mid = p0.y + 0.5f * h;
    s.a0 = p0;
    s.a1 = ImVec2(p1.x, mid - 0.5f * gap);
    s.b0 = ImVec2(p0.x, mid + 0.5f * gap);
    s.b1 = p1;
  }
  return s;
}

}  // namespace mpc::gui
