// Ballbot simulation structure (models/ballbot.cpp, models/ballbot3d.cpp): the open-loop plant
// with the torque actuator, the 500 Hz balancing loop against the continuous closed loop the
// MPC plans on, torque saturation, the hardware command path (selector, K_mpc, eq. 49), and the
// 3D model of two decoupled planes.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "mpc/model/integrator.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"

// The model file's helpers (defined in models/ballbot.cpp).
namespace mpc::ballbot {
Eigen::Vector4d open_loop_dynamics(const ModelParameters& p, const Eigen::Vector4d& x, double tau);
void open_loop_linearization(const ModelParameters& p, Eigen::Matrix4d& A, Eigen::Vector4d& B);
Eigen::RowVector4d balancing_gain(const ModelParameters& p);
}  // namespace mpc::ballbot

using namespace mpc;

namespace {

const RobotModel& planar() { return builtin_models().get("ballbot"); }
const RobotModel& model3d() { return builtin_models().get("ballbot3d"); }

/// The sampled inner loop as a simulator runs it: every inner_period the actuator is computed
/// from the held command, saturated and held while RK4 (4 substeps) integrates sim_dynamics.
/// record(t, xs, actuator_before_saturation, actuator) after each update.
template <class Record>
Eigen::VectorXd run_inner_loop(const Plant& plant, Eigen::VectorXd xs, const Eigen::VectorXd& command, double duration,
                               Record record) {
  const double h = plant.inner_period();
  const int periods = static_cast<int>(std::llround(duration / h));
  Eigen::VectorXd raw(plant.actuator_nu()), a(plant.actuator_nu());
  const Eigen::VectorXd lo = plant.actuator_min(), hi = plant.actuator_max();
  Rk4 rk(plant.sim_nx());
  for (int n = 0; n < periods; ++n) {
    const double t = n * h;
    plant.inner_control(t, xs, command, raw);
    a = raw.cwiseMax(lo).cwiseMin(hi);
    record(t, xs, raw, a);
    const OdeRhs f = [&](double tt, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
      plant.sim_dynamics(tt, x, a, d);
    };
    rk.integrate(f, t, t + h, xs, 4);
  }
  return xs;
}

}  // namespace

TEST_CASE("ballbot simulation plant: open-loop eq. 12-16 with the torque actuator", "[ballbot][models]") {
  const ModelParameters P = planar().default_parameters();
  const auto plant = planar().make_plant(P);
  CHECK(plant->sim_nx() == 4);
  CHECK(plant->actuator_nu() == 1);
  CHECK(plant->inner_period() == 0.002);  // 500 Hz
  CHECK(plant->actuator_min()(0) == -20.0);
  CHECK(plant->actuator_max()(0) == 20.0);
  const Eigen::Vector4d x(0.7, 0.15, -0.4, 0.3), u_hat(1.0, 0.05, 0.2, 0.0);
  Eigen::VectorXd xs(4), a(1), d(4);
  plant->sim_state(x, xs);
  CHECK(xs == Eigen::VectorXd(x));
  // τ = K (û − x), before saturation (the sign convention of eq. 20-21: A_cl = A − B K).
  const Eigen::RowVector4d K = ballbot::balancing_gain(P);
  plant->inner_control(0.0, xs, u_hat, a);
  CHECK(a(0) == Approx(K.dot(u_hat - x)).epsilon(1e-14));
  const Eigen::VectorXd big = Eigen::Vector4d(0.0, 1.0, 0.0, 0.0);
  plant->inner_control(0.0, xs, big, a);
  CHECK(std::abs(a(0)) > 20.0);  // the law itself is unsaturated; the simulator clamps to the bounds
  a(0) = 3.5;
  plant->sim_dynamics(0.0, xs, a, d);
  CHECK((d - ballbot::open_loop_dynamics(P, x, 3.5)).cwiseAbs().maxCoeff() < 1e-14);
  // The continuous loop (dynamics) is the open loop driven by the saturated law.
  plant->dynamics(0.0, x, u_hat, d);
  CHECK((d - ballbot::open_loop_dynamics(P, x, std::clamp(K.dot(u_hat - x), -20.0, 20.0))).cwiseAbs().maxCoeff() <
        1e-14);
  std::vector<std::string> names = plant->output_names();
  REQUIRE(names == std::vector<std::string>{"ball_position"});
  Eigen::VectorXd out(1);
  plant->outputs(0.0, xs, a, out);
  CHECK(out(0) == Approx(P.get("ball_radius") * x(0)));
}

TEST_CASE("500 Hz balancing loop follows the continuous closed loop within the hold-delay bound", "[ballbot]") {
  const ModelParameters P = planar().default_parameters();
  const auto plant = planar().make_plant(P);
  const double h = plant->inner_period();
  // Premise of the bound: the loop is slow against the sampling (|λ| h ≪ 1 for every closed-loop pole).
  const ContinuousModel lin = plant->linearize();
  const double fastest = lin.A.eigenvalues().cwiseAbs().maxCoeff();
  INFO("fastest closed-loop pole " << fastest << " rad/s");
  CHECK(fastest * h < 0.1);
  // Step setpoints from rest: ball angle 4 rad (0.3 m) and, separately, a lean of 0.05 rad.
  for (const Eigen::Vector4d& step : {Eigen::Vector4d(4.0, 0, 0, 0), Eigen::Vector4d(0, 0.05, 0, 0)}) {
    const double T = 6.0, hc = h / 8;  // continuous reference: RK4 on dynamics() with a fine step
    const int n_c = static_cast<int>(std::llround(T / hc));
    Eigen::MatrixXd xc(4, static_cast<int>(std::llround(T / h)) + 1);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
    Eigen::Vector4d max_rate = Eigen::Vector4d::Zero();
    Rk4 rk(4);
    const OdeRhs f = [&](double t, const Eigen::Ref<const Eigen::VectorXd>& s, Eigen::Ref<Eigen::VectorXd> d) {
      plant->dynamics(t, s, step, d);
    };
    Eigen::VectorXd d(4);
    for (int i = 0; i <= n_c; ++i) {
      if (i % 8 == 0) xc.col(i / 8) = x;
      plant->dynamics(0.0, x, step, d);
      max_rate = max_rate.cwiseMax(d.cwiseAbs());
      if (i < n_c) rk.integrate(f, i * hc, (i + 1) * hc, x, 1);
    }
    // Sampled loop, command held.
    Eigen::Vector4d max_err = Eigen::Vector4d::Zero();
    double max_tau = 0;
    int n = 0;
    run_inner_loop(*plant, Eigen::VectorXd::Zero(4), step, T,
                   [&](double, const Eigen::VectorXd& xs, const Eigen::VectorXd&, const Eigen::VectorXd& a) {
                     max_err = max_err.cwiseMax((xs - xc.col(n)).cwiseAbs());
                     max_tau = std::max(max_tau, std::abs(a(0)));
                     ++n;
                   });
    // Bound: the zero-order hold of period h is, to first order in h, a delay of h/2 (the held
    // value is the sample at the start of the interval: on average h/2 old), so the sampled
    // response is ≈ x_c(t − h/2) and |x_d − x_c| ≲ (h/2) max|ẋ_c|. The bound allows twice that,
    // h max|ẋ_c| per state, for the second-order effect of the delay on the loop (|λ| h < 0.1).
    const Eigen::Vector4d bound = h * max_rate;
    INFO("step " << step.transpose() << ": max error " << max_err.transpose() << ", bound " << bound.transpose()
                 << ", max |tau| " << max_tau);
    CHECK(max_tau < 20.0);  // unsaturated: the comparison is of the linear loops' sampling only
    for (int i = 0; i < 4; ++i) CHECK(max_err(i) <= bound(i));
    // Both settle: the ball-angle step at its setpoint, the lean step (a lean cannot be held at
    // rest) back upright and rolling to rest.
    const Eigen::Vector4d end = xc.col(xc.cols() - 1);
    if (step(0) != 0) CHECK(end(0) == Approx(step(0)).epsilon(0.02));
    CHECK(std::abs(end(1)) < 1e-3);
    CHECK(std::abs(end(2)) < 0.05);
  }
}

TEST_CASE("ballbot torque saturates at 20 N m in the sampled loop", "[ballbot]") {
  const ModelParameters P = planar().default_parameters();
  const auto plant = planar().make_plant(P);
  const Eigen::Vector4d command(0, 0.3, 0, 0);  // a large lean step: the raw law asks far beyond 20 N m
  double max_raw = 0, max_applied = 0;
  run_inner_loop(*plant, Eigen::VectorXd::Zero(4), command, 0.05,
                 [&](double, const Eigen::VectorXd&, const Eigen::VectorXd& raw, const Eigen::VectorXd& a) {
                   max_raw = std::max(max_raw, std::abs(raw(0)));
                   max_applied = std::max(max_applied, std::abs(a(0)));
                 });
  INFO("max raw " << max_raw << " N m");
  CHECK(max_raw > 20.0);
  CHECK(max_applied == 20.0);
}

TEST_CASE("ballbot hardware variant passes only phi, scaled by K_mpc and low-pass filtered (eq. 49)", "[ballbot]") {
  ModelParameters P = planar().default_parameters();
  P.set("hardware_variant", 1.0);
  const auto plant = planar().make_plant(P);
  REQUIRE(plant->sim_nx() == 5);
  REQUIRE(plant->actuator_nu() == 2);
  CHECK(plant->actuator_max()(0) == 20.0);
  const double k_mpc = P.get("k_mpc"), h = plant->inner_period();
  CHECK(k_mpc == 0.5);
  const double beta = 1.0 - std::exp(-2.0 * std::numbers::pi * P.get("lowpass_cutoff_hz") * h);
  const Eigen::RowVector4d K = ballbot::balancing_gain(P);
  Eigen::VectorXd xs(5), a(2), b(2);
  xs << 0.4, 0.02, 0.3, -0.1, 0.01;  // filter state y = 0.01
  const Eigen::Vector4d u1(1.0, 0.06, 2.0, 0.5);
  plant->inner_control(0.0, xs, u1, a);
  // Changing every setpoint but φ changes nothing.
  plant->inner_control(0.0, xs, Eigen::Vector4d(-7.0, 0.06, -3.0, 9.0), b);
  CHECK(a == b);
  // The lean command path: φ' = β K_mpc φ_mpc + (1 − β) y; setpoints [θ, φ', 0, 0].
  const double lean = beta * k_mpc * 0.06 + (1 - beta) * 0.01;
  const Eigen::Vector4d x = xs.head(4);
  CHECK(a(0) == Approx(K.dot(Eigen::Vector4d(x(0), lean, 0, 0) - x)).epsilon(1e-12));
  CHECK(a(1) == Approx(k_mpc * 0.06));  // the filter input
  plant->inner_control(0.0, xs, Eigen::Vector4d(1.0, 0.16, 2.0, 0.5), b);
  CHECK(b(0) - a(0) == Approx(K(1) * beta * k_mpc * 0.1).epsilon(1e-9));
  // Over the sampled loop the filter state follows eq. 49 step by step: y_n = r (1 − (1 − β)^n).
  const double phi_mpc = 0.04;
  int n = 0;
  double worst = 0;
  Eigen::VectorXd start = Eigen::VectorXd::Zero(5);
  run_inner_loop(*plant, start, Eigen::Vector4d(0, phi_mpc, 0, 0), 0.2,
                 [&](double, const Eigen::VectorXd& s, const Eigen::VectorXd&, const Eigen::VectorXd&) {
                   worst = std::max(worst, std::abs(s(4) - k_mpc * phi_mpc * (1 - std::pow(1 - beta, n))));
                   ++n;
                 });
  CHECK(worst < 1e-10);
  // The hardware loop (no ball-position feedback) still balances: θ is its only marginal mode.
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  ballbot::open_loop_linearization(P, A, B);
  Eigen::RowVector4d Khw = K;
  Khw(0) = 0;
  const Eigen::Vector4cd ev = (A - B * Khw).eigenvalues();
  int zero = 0;
  for (int i = 0; i < 4; ++i) {
    if (std::abs(ev(i)) < 1e-9) {
      ++zero;
    } else {
      CHECK(ev(i).real() < 0);
    }
  }
  CHECK(zero == 1);
  // Bad variant values are rejected.
  P.set("hardware_variant", 2.0);
  CHECK_THROWS(planar().make_plant(P));
}

TEST_CASE("ballbot3d is two planar ballbots: block-diagonal along its subsystems", "[ballbot][models]") {
  const ModelParameters P = model3d().default_parameters();
  const auto plant = model3d().make_plant(P);
  const auto flat = planar().make_plant(planar().default_parameters());
  REQUIRE(model3d().nx() == 8);
  REQUIRE(model3d().nu() == 8);
  CHECK(model3d().default_session == "ballbot_circle.yaml");
  CHECK(model3d().state_names[0] == "theta_x");
  CHECK(model3d().state_names[4] == "theta_y");
  // Same parameter set as the planar model.
  REQUIRE(P.items().size() == planar().default_parameters().items().size());
  for (size_t i = 0; i < P.items().size(); ++i)
    CHECK(P.items()[i].name == planar().default_parameters().items()[i].name);

  const auto subs = plant->subsystems();
  REQUIRE(subs.size() == 2);
  CHECK(subs[0].name == "x plane");
  CHECK(subs[1].name == "y plane");
  std::vector<int> seen_x(8, 0), seen_u(8, 0);
  for (const auto& s : subs) {
    for (int i : s.states) ++seen_x[i];
    for (int i : s.inputs) ++seen_u[i];
  }
  CHECK(seen_x == std::vector<int>(8, 1));  // a partition of states and inputs
  CHECK(seen_u == std::vector<int>(8, 1));

  const ContinuousModel lin = plant->linearize(), lp = flat->linearize();
  for (size_t a = 0; a < subs.size(); ++a) {
    for (size_t b = 0; b < subs.size(); ++b) {
      for (int i : subs[a].states) {
        for (int j : subs[b].states) {
          if (a != b) CHECK(lin.A(i, j) == 0.0);
        }
        for (int j : subs[b].inputs) {
          if (a != b) CHECK(lin.B(i, j) == 0.0);
        }
      }
    }
    // Same numbers up to rounding: the compiler may contract the two models' expressions into
    // FMAs differently (-march=native), so the last bits can differ.
    CHECK((lin.A.block(4 * static_cast<int>(a), 4 * static_cast<int>(a), 4, 4) - lp.A).cwiseAbs().maxCoeff() <=
          1e-12 * (1.0 + lp.A.cwiseAbs().maxCoeff()));
    CHECK((lin.B.block(4 * static_cast<int>(a), 4 * static_cast<int>(a), 4, 4) - lp.B).cwiseAbs().maxCoeff() <=
          1e-12 * (1.0 + lp.B.cwiseAbs().maxCoeff()));
  }
  // Finite differences away from the origin too (θ does not enter the dynamics).
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(8);
  x0(0) = 3.0;
  x0(4) = -12.0;
  const ContinuousModel num = linearize_numeric(*plant, x0, x0);
  CHECK((lin.A - num.A).cwiseAbs().maxCoeff() < 1e-5 * (1 + lin.A.cwiseAbs().maxCoeff()));
  CHECK((lin.B - num.B).cwiseAbs().maxCoeff() < 1e-5 * (1 + lin.B.cwiseAbs().maxCoeff()));

  // The nonlinear dynamics of each plane are the planar model's, with no cross-talk.
  Eigen::VectorXd x(8), u(8), d(8), dp(4);
  x << 0.3, 0.1, -0.5, 0.2, -1.0, -0.05, 0.4, -0.3;
  u << 0.5, 0.0, 0.1, 0.0, 2.0, 0.02, -0.1, 0.0;
  plant->dynamics(0.0, x, u, d);
  for (int i = 0; i < 2; ++i) {
    flat->dynamics(0.0, x.segment(4 * i, 4), u.segment(4 * i, 4), dp);
    CHECK((d.segment(4 * i, 4) - dp).cwiseAbs().maxCoeff() == 0.0);
  }
  // Simulation structure per plane: two torques, each limited; inner law and open loop per plane.
  CHECK(plant->sim_nx() == 8);
  CHECK(plant->actuator_nu() == 2);
  CHECK(plant->inner_period() == 0.002);
  CHECK(plant->actuator_max() == Eigen::Vector2d(20, 20));
  CHECK(plant->actuator_min() == Eigen::Vector2d(-20, -20));
  Eigen::VectorXd a(2), ap(1), xsd(8);
  plant->inner_control(0.0, x, u, a);
  for (int i = 0; i < 2; ++i) {
    flat->inner_control(0.0, x.segment(4 * i, 4), u.segment(4 * i, 4), ap);
    CHECK(a(i) == ap(0));
  }
  a << 4.0, -6.0;
  plant->sim_dynamics(0.0, x, a, xsd);
  for (int i = 0; i < 2; ++i) {
    ap(0) = a(i);
    flat->sim_dynamics(0.0, x.segment(4 * i, 4), ap, dp);
    CHECK((xsd.segment(4 * i, 4) - dp).cwiseAbs().maxCoeff() == 0.0);
  }
  Eigen::VectorXd out(2);
  REQUIRE(plant->output_names() == std::vector<std::string>{"x_ball", "y_ball"});
  plant->outputs(0.0, x, a, out);
  CHECK(out(0) == Approx(P.get("ball_radius") * x(0)));
  CHECK(out(1) == Approx(P.get("ball_radius") * x(4)));
}

TEST_CASE("ballbot3d hardware variant carries one filter state and input per plane", "[ballbot]") {
  ModelParameters P = model3d().default_parameters();
  P.set("hardware_variant", 1.0);
  const auto plant = model3d().make_plant(P);
  CHECK(plant->sim_nx() == 10);
  CHECK(plant->actuator_nu() == 4);
  const Eigen::VectorXd hi = plant->actuator_max();
  CHECK(hi(0) == 20.0);
  CHECK(hi(1) == 20.0);
  CHECK(std::isinf(hi(2)));
  Eigen::VectorXd xs = Eigen::VectorXd::Zero(10), u = Eigen::VectorXd::Zero(8), a(4);
  u(1) = 0.1;   // x-plane lean command
  u(5) = -0.2;  // y-plane lean command
  plant->inner_control(0.0, xs, u, a);
  CHECK(a(2) == Approx(0.5 * 0.1));
  CHECK(a(3) == Approx(0.5 * -0.2));
  CHECK(a(0) * a(1) < 0);  // opposite leans, opposite torques
}
