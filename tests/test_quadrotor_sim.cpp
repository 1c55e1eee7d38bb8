// Quadrotor simulation structure (models/quadrotor.cpp): rigid-body plant with the attitude PD
// loop at 2.5 ms, its agreement with the first-order attitude model of eq. 8-9, and the
// disturbance offsets the MPC model compensates.
#include <catch2/catch.hpp>
#include <cmath>

#include "mpc/model/integrator.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"

using namespace mpc;

namespace {

const RobotModel& quad() { return builtin_models().get("quadrotor"); }

/// Sampled inner loop: every inner_period the PD computes the actuator from the held command,
/// saturated to the actuator bounds and held while RK4 integrates sim_dynamics. Calls
/// record(t, xs) after each inner period.
template <class Record>
Eigen::VectorXd run_inner_loop(const Plant& plant, Eigen::VectorXd xs, const Eigen::VectorXd& command, double duration,
                               Record record) {
  const double h = plant.inner_period();
  const int periods = static_cast<int>(std::llround(duration / h));
  Eigen::VectorXd a(plant.actuator_nu());
  const Eigen::VectorXd lo = plant.actuator_min(), hi = plant.actuator_max();
  Rk4 rk(plant.sim_nx());
  for (int n = 0; n < periods; ++n) {
    const double t = n * h;
    plant.inner_control(t, xs, command, a);
    a = a.cwiseMax(lo).cwiseMin(hi);
    const OdeRhs f = [&](double tt, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
      plant.sim_dynamics(tt, x, a, d);
    };
    rk.integrate(f, t, t + h, xs, 5);
    record(t + h, xs);
  }
  return xs;
}

/// Last time the signal is outside ±band·|final| around its final value (2% settling time).
struct Settling {
  double final_value = 0, band = 0.02, last_outside = 0;
  void add(double t, double y) {
    if (std::abs(y - final_value) > band * std::abs(final_value)) last_outside = t;
  }
};

}  // namespace

TEST_CASE("quadrotor simulation state, actuator and bounds", "[quadrotor][models]") {
  const auto P = quad().default_parameters();
  const auto plant = quad().make_plant(P);
  CHECK(plant->sim_nx() == 12);
  CHECK(plant->actuator_nu() == 4);
  CHECK(plant->inner_period() == 0.0025);
  CHECK(P.get("attitude_kp") == 100.0);
  // Thrust saturation from the parameters; torques unbounded.
  CHECK(plant->actuator_min()(3) == P.get("thrust_min"));
  CHECK(plant->actuator_max()(3) == P.get("thrust_max"));
  CHECK(std::isinf(plant->actuator_max()(0)));
  // The MPC state sits first, in the MPC's order; yaw and body rates start at rest.
  const Eigen::VectorXd x = (Eigen::VectorXd(8) << 1, 2, 3, 0.1, 0.2, 0.3, 0.05, -0.04).finished();
  Eigen::VectorXd xs(12);
  plant->sim_state(x, xs);
  CHECK(xs.head(8) == x);
  CHECK(xs.tail(4).isZero());
  // Translational part of sim_dynamics equals the MPC model's (eq. 2-4 at ψ = 0) for the same thrust.
  Eigen::VectorXd u(3), f(8), fs(12), a(4);
  u << 0.02, -0.03, 10.5;
  plant->dynamics(0.0, x, u, f);
  a << 0, 0, 0, u(2);
  plant->sim_dynamics(0.0, xs, a, fs);
  CHECK((fs.head(6) - f.head(6)).cwiseAbs().maxCoeff() < 1e-14);
  CHECK(fs.segment(6, 6).isZero());  // no rates, no torque: attitude stays
}

TEST_CASE("quadrotor hover with zero torques is an equilibrium of the simulation plant", "[quadrotor][models]") {
  auto P = quad().default_parameters();
  const auto plant = quad().make_plant(P);
  const double g = P.get("gravity");
  Eigen::VectorXd xs = Eigen::VectorXd::Zero(12), a(4), f(12);
  a << 0, 0, 0, g;
  plant->sim_dynamics(0.0, xs, a, f);
  CHECK(f.cwiseAbs().maxCoeff() < 1e-14);
  // Yaw and position do not matter at hover; the inner loop at the hover command gives zero torques.
  xs << 3, -2, 5, 0, 0, 0, 0, 0, 0.0, 0, 0, 0;
  plant->inner_control(0.0, xs, plant->operating_input(), a);
  CHECK(a.head(3).cwiseAbs().maxCoeff() < 1e-14);
  CHECK(a(3) == Approx(g));
  plant->sim_dynamics(0.0, xs, a, f);
  CHECK(f.cwiseAbs().maxCoeff() < 1e-14);
  // Same with disturbance offsets: the operating input compensates them.
  P.set("roll_offset", 0.03);
  P.set("pitch_offset", -0.02);
  P.set("thrust_offset", -0.7);
  const auto off = quad().make_plant(P);
  off->inner_control(0.0, xs, off->operating_input(), a);
  off->sim_dynamics(0.0, xs, a, f);
  CHECK(f.cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("rigid-body attitude dynamics: Euler kinematics and gyroscopic coupling", "[quadrotor]") {
  const auto plant = quad().make_plant(quad().default_parameters());
  const auto P = quad().default_parameters();
  const Eigen::Vector3d J(P.get("inertia_xx"), P.get("inertia_yy"), P.get("inertia_zz"));
  // Torque-free rotation conserves the kinetic energy ½ ωᵀJω and the angular momentum norm |Jω|.
  Eigen::VectorXd xs = Eigen::VectorXd::Zero(12);
  xs.tail(3) << 0.8, -0.5, 1.2;
  xs(7) = 0.1;
  const double E0 = 0.5 * xs.tail(3).dot(J.cwiseProduct(xs.tail(3)));
  const double L0 = J.cwiseProduct(xs.tail(3)).norm();
  Eigen::VectorXd a(4);
  a << 0, 0, 0, P.get("gravity");
  Rk4 rk(12);
  const OdeRhs f = [&](double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
    plant->sim_dynamics(t, x, a, d);
  };
  rk.integrate(f, 0.0, 1.0, xs, 2000);
  const Eigen::Vector3d w = xs.tail(3);
  CHECK(0.5 * w.dot(J.cwiseProduct(w)) == Approx(E0).epsilon(1e-9));
  CHECK(J.cwiseProduct(w).norm() == Approx(L0).epsilon(1e-9));
  CHECK(std::abs(w(0) - 0.8) > 1e-3);  // the gyroscopic term really coupled the axes
  // Euler-angle rates at a tilted attitude: [φ̇, θ̇, ψ̇] = W(φ, θ) ω (ZYX), checked at one point.
  Eigen::VectorXd x2 = Eigen::VectorXd::Zero(12), d(12);
  const double phi = 0.3, th = -0.2;
  x2(6) = phi;
  x2(7) = th;
  x2.tail(3) << 0.4, 0.7, -0.9;
  plant->sim_dynamics(0.0, x2, a, d);
  const double p = 0.4, q = 0.7, r = -0.9;
  CHECK(d(6) == Approx(p + std::tan(th) * (q * std::sin(phi) + r * std::cos(phi))));
  CHECK(d(7) == Approx(q * std::cos(phi) - r * std::sin(phi)));
  CHECK(d(8) == Approx((q * std::sin(phi) + r * std::cos(phi)) / std::cos(th)));
}

TEST_CASE("attitude PD at 2.5 ms settles like the first-order attitude model of eq. 8-9", "[quadrotor]") {
  const auto P = quad().default_parameters();
  const auto plant = quad().make_plant(P);
  const double k = P.get("attitude_gain"), tau = P.get("attitude_time_constant");
  const double kp = P.get("attitude_kp"), kd = P.get("attitude_kd");
  // The design: ω_n = √K_p = 1/τ and ζ = K_d / (2 ω_n) = 0.82.
  CHECK(std::sqrt(kp) == Approx(1.0 / tau));
  CHECK(kd / (2.0 * std::sqrt(kp)) == Approx(0.82));
  const double phi_cmd = 0.2, theta_cmd = -0.15;  // within the MPC's 20° bounds
  Eigen::VectorXd command(3);
  command << phi_cmd, theta_cmd, P.get("gravity");
  Eigen::VectorXd xs = Eigen::VectorXd::Zero(12);
  Settling s_phi{k * phi_cmd}, s_theta{k * theta_cmd};
  const double zeta = 0.82, wn = 1.0 / tau, wd = wn * std::sqrt(1 - zeta * zeta);
  double max_dev = 0, overshoot = 0;
  xs = run_inner_loop(*plant, xs, command, 2.0, [&](double t, const Eigen::VectorXd& x) {
    s_phi.add(t, x(6));
    s_theta.add(t, x(7));
    // Ideal continuous second-order response of the same loop (exact for a single axis).
    const double y2 =
        1 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    max_dev = std::max(max_dev, std::abs(x(6) / (k * phi_cmd) - y2));
    overshoot = std::max(overshoot, x(6) / (k * phi_cmd) - 1);
  });
  const double ts_first_order = tau * std::log(50.0);  // 2% settling of 1 − exp(−t/τ)
  INFO("settling phi " << s_phi.last_outside << " s, theta " << s_theta.last_outside << " s, first order "
                       << ts_first_order << " s; max deviation from the continuous PD loop " << max_dev
                       << ", overshoot " << overshoot);
  CHECK(xs(6) == Approx(k * phi_cmd).epsilon(1e-4));
  CHECK(xs(7) == Approx(k * theta_cmd).epsilon(1e-4));
  CHECK(std::abs(xs(8)) < 1e-3);  // yaw held
  CHECK(s_phi.last_outside == Approx(ts_first_order).margin(0.02));
  CHECK(s_theta.last_outside == Approx(ts_first_order).margin(0.02));
  CHECK(overshoot < 0.03);
  // The 2.5 ms zero-order hold acts like a 1.25 ms delay: against a response whose slope is at
  // most ≈ 0.45 ω_n per unit step that is < 0.6% of the step (2% allowed for the 2-axis coupling).
  CHECK(max_dev < 0.02);
}

TEST_CASE("quadrotor thrust saturates at thrust_max", "[quadrotor]") {
  const auto P = quad().default_parameters();
  const auto plant = quad().make_plant(P);
  Eigen::VectorXd command(3);
  command << 0, 0, 40.0;  // far above 2 g
  double vz_rate = 0;
  Eigen::VectorXd xs = Eigen::VectorXd::Zero(12);
  xs = run_inner_loop(*plant, xs, command, 0.1, [&](double, const Eigen::VectorXd&) {});
  vz_rate = xs(5) / 0.1;
  CHECK(vz_rate == Approx(P.get("thrust_max") - P.get("gravity")).epsilon(1e-9));
}

TEST_CASE("quadrotor linearization matches finite differences with offsets and external forces",
          "[quadrotor][models]") {
  auto P = quad().default_parameters();
  P.set("roll_offset", 0.04);
  P.set("pitch_offset", -0.03);
  P.set("thrust_offset", 0.8);
  P.set("external_force_x", 2.0);
  P.set("external_force_z", -5.0);
  const auto plant = quad().make_plant(P);
  CHECK_FALSE(plant->operating_point_is_equilibrium());  // the external force pushes
  const ContinuousModel lin = plant->linearize();
  const ContinuousModel num = linearize_numeric(*plant, plant->operating_state(), plant->operating_input());
  CHECK((lin.A - num.A).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((lin.B - num.B).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((lin.c - num.c).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(lin.A(3, 7) == Approx(P.get("gravity")));  // the applied hover thrust is g
}

TEST_CASE("with offsets the MPC model's equilibrium input differs by exactly the offsets", "[quadrotor][models]") {
  auto P = quad().default_parameters();
  const auto equilibrium_input = [](const Plant& plant) {
    // 0 = A·0 + B u + c  ⇒  u = −B⁺ c (B has full column rank; the residual must vanish).
    const ContinuousModel lin = plant.linearize();
    const Eigen::VectorXd u = lin.B.colPivHouseholderQr().solve(-lin.c);
    CHECK((lin.B * u + lin.c).cwiseAbs().maxCoeff() < 1e-12);
    return u;
  };
  const auto nominal = quad().make_plant(P);
  const Eigen::VectorXd u0 = equilibrium_input(*nominal);
  CHECK(u0(2) == Approx(P.get("gravity")));
  const double phi_o = 0.05, theta_o = -0.02, T_o = 0.6;
  P.set("roll_offset", phi_o);
  P.set("pitch_offset", theta_o);
  P.set("thrust_offset", T_o);
  const auto off = quad().make_plant(P);
  CHECK(off->operating_point_is_equilibrium());
  const Eigen::VectorXd u1 = equilibrium_input(*off);
  CHECK(u1(0) - u0(0) == Approx(-phi_o).margin(1e-14));
  CHECK(u1(1) - u0(1) == Approx(-theta_o).margin(1e-14));
  CHECK(u1(2) - u0(2) == Approx(-T_o).margin(1e-12));
  CHECK((off->operating_input() - u1).cwiseAbs().maxCoeff() < 1e-12);
  // The nonlinear model with the offsets applied rests at hover under that input.
  Eigen::VectorXd f(8);
  off->dynamics(0.0, Eigen::VectorXd::Zero(8), u1, f);
  CHECK(f.cwiseAbs().maxCoeff() < 1e-12);
  // The offsets are applied by the plant: the same command tilts the offset plant towards φ̃.
  off->dynamics(0.0, Eigen::VectorXd::Zero(8), u0, f);
  CHECK(f(6) == Approx(P.get("attitude_gain") * phi_o / P.get("attitude_time_constant")));
  CHECK(f(5) == Approx(T_o));
}
