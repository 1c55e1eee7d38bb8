#pragma once
// What the robot panel draws for a model, and the geometry behind it: the view chosen by model
// name or state names, an equal-aspect world-to-screen map, and the poses of the drawn robots.
// Pure logic (no ImGui context needed), so tests check it without a display.
#include <imgui.h>

#include <string>
#include <string_view>
#include <vector>

namespace mpc::gui {

enum class RobotViewKind {
  state_bars,  ///< fallback: the state at the cursor as bars between its bounds
  cart_pole,   ///< side view of a wheeled inverted pendulum (Tumbller): x, theta
  ballbot,     ///< side view of a body on a rolling ball: theta (ball angle from the body), phi (lean)
  ballbot3d,   ///< two decoupled planar ballbots: top view of the ball path and the x-plane side view
  aerial,      ///< top (x-y) and side (x-z) views of a path in 3D with the reference (quadrotor)
  ground,      ///< top (x-y) view of a planar vehicle with its heading (differential drive)
  path2d,      ///< top (x-y) view of a point moving in the plane
};

const char* to_string(RobotViewKind kind);

/// The view for a model: by registry name first (tumbller, ballbot, ballbot3d, quadrotor,
/// diffdrive), else by the state names (x/x_dot/theta/theta_dot: cart_pole; theta/phi/...:
/// ballbot; theta_x/phi_x/theta_y/phi_y: ballbot3d; x, y, z: aerial; x, y, theta: ground;
/// x, y: path2d), else state_bars.
RobotViewKind select_robot_view(std::string_view model, const std::vector<std::string>& state_names);

/// Index of `name` in `names`, -1 when absent.
int index_of(const std::vector<std::string>& names, std::string_view name);

/// Axis-aligned world rectangle [m], grown point by point.
struct WorldBox {
  double x_min = 1e300, x_max = -1e300, y_min = 1e300, y_max = -1e300;
  void add(double x, double y);
  bool empty() const { return x_min > x_max || y_min > y_max; }
};

/// Equal-aspect map of a world rectangle (x right, y up) into a screen rectangle (y down),
/// centred, leaving `margin` pixels on each side.
struct WorldToScreen {
  double cx = 0.0, cy = 0.0;  ///< world point at the screen centre
  double scale = 1.0;         ///< [px/m]
  ImVec2 centre;              ///< screen centre [px]
  ImVec2 at(double x, double y) const {
    return {centre.x + static_cast<float>((x - cx) * scale), centre.y - static_cast<float>((y - cy) * scale)};
  }
  /// World coordinates of a screen point.
  double world_x(float px) const { return cx + (px - centre.x) / scale; }
  double world_y(float py) const { return cy - (py - centre.y) / scale; }
};

/// Fits `box` (spans below `min_span` grown around their centre) into [p0, p1] minus `margin`.
/// Every point of `box` maps inside [p0 + margin, p1 - margin].
WorldToScreen fit_world(const WorldBox& box, ImVec2 p0, ImVec2 p1, float margin, double min_span = 0.2);

/// Planar ballbot at state (theta, phi): ball of radius r rolling on the ground, body as a rod of
/// length `body_length` from the ball centre, leaning by phi (positive towards +x).
///   ball rotation ψ = θ + φ, ball centre (r ψ, r), body top = centre + L (sin φ, cos φ).
struct BallbotPose {
  double ball_x = 0.0;              ///< [m] r (θ + φ)
  double ball_y = 0.0;              ///< [m] r (centre height)
  double rotation = 0.0;            ///< [rad] ψ = θ + φ, clockwise seen with +x to the right
  double top_x = 0.0, top_y = 0.0;  ///< [m] end of the body
};
BallbotPose ballbot_pose(double theta, double phi, double radius, double body_length);

/// Split of a canvas into two views (side by side when wide, stacked otherwise).
struct CanvasSplit {
  ImVec2 a0, a1, b0, b1;
};
CanvasSplit split_canvas(ImVec2 p0, ImVec2 p1, float gap);

}  // namespace mpc::gui
