// Planar ballbot (models/ballbot.cpp): the Euler-Lagrange model of eq. 12-16, the LQR
// balancing loop and the closed-loop plant, and the shipped ramp and step sessions.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

#include "mpc/linalg/riccati_equations.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

// The model file's helpers (defined in models/ballbot.cpp, which has no header of its own).
namespace mpc::ballbot {
Eigen::Matrix2d mass_matrix(const ModelParameters& p, double phi);
Eigen::Vector2d coriolis(const ModelParameters& p, double phi, double phi_dot);
Eigen::Vector2d gravity_vector(const ModelParameters& p, double phi);
Eigen::Vector2d friction(const ModelParameters& p, double theta_dot);
Eigen::Vector4d open_loop_dynamics(const ModelParameters& p, const Eigen::Vector4d& x, double tau);
double energy(const ModelParameters& p, const Eigen::Vector4d& x);
void open_loop_linearization(const ModelParameters& p, Eigen::Matrix4d& A, Eigen::Vector4d& B);
Eigen::RowVector4d balancing_gain(const ModelParameters& p);
double balancing_torque(const Eigen::RowVector4d& K, double torque_limit,
                        const Eigen::Ref<const Eigen::VectorXd>& u_hat, const Eigen::Ref<const Eigen::VectorXd>& x);
double select_lean_command(const Eigen::Ref<const Eigen::VectorXd>& u_hat);
double scale_mpc_command(double phi_mpc, double gain = 0.5);
double low_pass_step(double beta, double raw, double previous);
}  // namespace mpc::ballbot

using namespace mpc;

namespace {

ModelParameters defaults() { return builtin_models().get("ballbot").default_parameters(); }

/// RK4 steps of the open-loop model with a constant torque.
Eigen::Vector4d rk4(const ModelParameters& p, Eigen::Vector4d x, double tau, double h, int steps) {
  for (int i = 0; i < steps; ++i) {
    const Eigen::Vector4d k1 = ballbot::open_loop_dynamics(p, x, tau);
    const Eigen::Vector4d k2 = ballbot::open_loop_dynamics(p, x + 0.5 * h * k1, tau);
    const Eigen::Vector4d k3 = ballbot::open_loop_dynamics(p, x + 0.5 * h * k2, tau);
    const Eigen::Vector4d k4 = ballbot::open_loop_dynamics(p, x + h * k3, tau);
    x += (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

struct Run {
  Scenario scenario;
  Trace trace;
  Metrics metrics;
};

Run run_file(const std::string& file) {
  const Session s = load_session(test::source_path("sessions/" + file));
  Run r{build_scenario(s), {}, {}};
  Simulator sim(r.scenario);
  r.trace = sim.run();
  r.metrics = compute_metrics(r.trace, r.scenario.problem);
  return r;
}

}  // namespace

TEST_CASE("ballbot parameters come from Table I", "[ballbot][models]") {
  const ModelParameters p = defaults();
  CHECK(p.get("com_height") == 0.5);
  CHECK(p.get("ball_radius") == 0.0762);
  CHECK(p.get("ball_mass") == 1.3);
  CHECK(p.get("ball_inertia") == 0.006);
  CHECK(p.get("body_mass") == 16.0);
  CHECK(p.get("body_inertia") == 3.0);
  CHECK(p.get("coulomb_friction") == 0.0);  // friction off by default, as in the paper's model
  CHECK(p.get("viscous_friction") == 0.0);
  const RobotModel& m = builtin_models().get("ballbot");
  CHECK(m.default_session == "ballbot_step.yaml");
  CHECK(m.state_names == std::vector<std::string>{"theta", "phi", "theta_dot", "phi_dot"});
  CHECK(m.input_names == std::vector<std::string>{"theta_sp", "phi_sp", "theta_dot_sp", "phi_dot_sp"});
}

TEST_CASE("ballbot inertia matrix is symmetric positive definite at every lean", "[ballbot]") {
  const ModelParameters p = defaults();
  const double r = p.get("ball_radius"), l = p.get("com_height"), mb = p.get("body_mass");
  const double alpha = p.get("ball_inertia") + (p.get("ball_mass") + mb) * r * r, beta = mb * r * l,
               gamma = p.get("body_inertia") + mb * l * l;
  // Eq. 13 entries from Table I.
  CHECK(ballbot::mass_matrix(p, 0.0)(0, 0) == Approx(alpha));
  CHECK(ballbot::mass_matrix(p, 0.0)(0, 1) == Approx(alpha + beta));
  CHECK(ballbot::mass_matrix(p, 0.0)(1, 1) == Approx(alpha + gamma + 2 * beta));
  for (int i = -180; i <= 180; i += 5) {
    const double phi = i * std::numbers::pi / 180.0;
    const Eigen::Matrix2d M = ballbot::mass_matrix(p, phi);
    INFO("phi = " << phi);
    CHECK(M(0, 1) == M(1, 0));
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(M).eigenvalues();
    CHECK(ev.minCoeff() > 0);
    // det M = α γ − β² cos²φ: α γ > β² keeps it positive (Cauchy-Schwarz on the kinetic energy).
    CHECK(M.determinant() == Approx(alpha * gamma - std::pow(beta * std::cos(phi), 2)).epsilon(1e-12));
  }
}

TEST_CASE("ballbot dynamics satisfy eq. 12 with the torque on the ball coordinate", "[ballbot]") {
  ModelParameters p = defaults();
  p.set("viscous_friction", 0.17);  // include friction so eq. 16 is exercised
  p.set("coulomb_friction", 4.39);
  const Eigen::Vector4d xs[] = {{0.3, 0.2, 1.5, -0.7}, {-4.0, -1.1, -2.0, 3.0}, {10.0, 2.5, 0.4, 0.1}};
  for (const auto& x : xs) {
    for (double tau : {0.0, 3.0, -12.0}) {
      const Eigen::Vector4d xd = ballbot::open_loop_dynamics(p, x, tau);
      CHECK(xd(0) == x(2));
      CHECK(xd(1) == x(3));
      const Eigen::Vector2d lhs = ballbot::mass_matrix(p, x(1)) * xd.tail<2>() + ballbot::coriolis(p, x(1), x(3)) +
                                  ballbot::gravity_vector(p, x(1)) + ballbot::friction(p, x(2));
      CHECK(lhs(0) == Approx(tau).margin(1e-9));
      CHECK(lhs(1) == Approx(0.0).margin(1e-9));
    }
  }
}

TEST_CASE("unforced frictionless ballbot conserves energy; the torque's power is tau * theta_dot", "[ballbot]") {
  const ModelParameters p = defaults();
  // A large motion: the body falls from 0.4 rad with the ball rolling, through the horizontal.
  Eigen::Vector4d x(0.0, 0.4, 2.0, -0.5);
  const double E0 = ballbot::energy(p, x);
  const double h = 1e-4;
  double max_drift = 0;
  for (int k = 0; k < 20; ++k) {  // 2 s
    x = rk4(p, x, 0.0, h, 1000);
    max_drift = std::max(max_drift, std::abs(ballbot::energy(p, x) - E0));
  }
  INFO("E0 = " << E0 << " J, final phi = " << x(1) << " rad, max drift " << max_drift << " J");
  CHECK(std::abs(x(1)) > 1.0);  // it really fell: the energy check covers large angles
  CHECK(max_drift < 1e-8 * std::abs(E0));
  // With a torque, dE/dt = τ θ̇ (the torque does work through the relative ball angle θ only).
  const Eigen::Vector4d x1(0.5, 0.1, 1.2, -0.3);
  const double tau = 5.0;
  const Eigen::Vector4d x2 = rk4(p, x1, tau, 1e-5, 100);
  const double work = tau * (x2(0) - x1(0));
  CHECK(ballbot::energy(p, x2) - ballbot::energy(p, x1) == Approx(work).epsilon(1e-7));
}

TEST_CASE("closed-loop plant with setpoints equal to the state is the unforced ballbot", "[ballbot]") {
  const RobotModel& m = builtin_models().get("ballbot");
  const auto plant = m.make_plant(m.default_parameters());
  const Eigen::VectorXd x = Eigen::Vector4d(1.0, 0.3, -0.4, 0.8);
  Eigen::VectorXd f(4);
  plant->dynamics(0.0, x, x, f);  // û = x: τ = K (û − x) = 0
  CHECK((f - ballbot::open_loop_dynamics(m.default_parameters(), x, 0.0)).cwiseAbs().maxCoeff() < 1e-14);
}

TEST_CASE("CARE solver matches the scalar closed form", "[ballbot][lqr]") {
  for (double a : {-2.0, 0.0, 3.0}) {
    const double b = 2.0, q = 5.0, r = 0.5;
    const Eigen::MatrixXd S =
        mpc::solve_care(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                        Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r), "test");
    // 2 a s − b² s² / r + q = 0, stabilizing root s = r (a + sqrt(a² + b² q / r)) / b².
    CHECK(S(0, 0) == Approx(r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b)).epsilon(1e-12));
  }
}

TEST_CASE("balancing gain is the LQR solution and stabilizes the open-loop linearization", "[ballbot][lqr]") {
  const ModelParameters p = defaults();
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  ballbot::open_loop_linearization(p, A, B);
  // Upright is unstable without the loop: a real pole at +sqrt(A(3,1)) from gravity.
  CHECK(A.eigenvalues().real().maxCoeff() > 1.0);
  const Eigen::MatrixXd Q =
      Eigen::Vector4d(p.get("lqr_q_theta"), p.get("lqr_q_phi"), p.get("lqr_q_theta_dot"), p.get("lqr_q_phi_dot"))
          .asDiagonal();
  const double rw = p.get("lqr_r");
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, rw);
  const Eigen::MatrixXd S = mpc::solve_care(A, B, Q, R, "test");
  const Eigen::MatrixXd res = mpc::care_residual(A, B, Q, R, S);
  INFO("S =\n" << S << "\nresidual =\n" << res);
  CHECK(res.cwiseAbs().maxCoeff() < 1e-9 * S.cwiseAbs().maxCoeff());
  CHECK((S - S.transpose()).cwiseAbs().maxCoeff() < 1e-9 * S.cwiseAbs().maxCoeff());
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues().minCoeff() > 0);

  const Eigen::RowVector4d K = ballbot::balancing_gain(p);
  CHECK((K - (B.transpose() * S / rw)).cwiseAbs().maxCoeff() < 1e-12 * K.cwiseAbs().maxCoeff());
  const Eigen::Matrix4d Acl = A - B * K;
  INFO("K = " << K << ", closed-loop eigenvalues " << Acl.eigenvalues().transpose());
  CHECK(Acl.eigenvalues().real().maxCoeff() < 0);

  // Optimality: the cost ∫ xᵀQx + τ R τ dt of the linear loop from x0 is x0ᵀ S x0, and any
  // perturbed gain costs more.
  auto cost = [&](const Eigen::RowVector4d& G, const Eigen::Vector4d& x0) {
    const Eigen::Matrix4d Ac = A - B * G;
    const Eigen::Matrix4d Qk = Q + G.transpose() * rw * G;
    Eigen::Vector4d x = x0;
    double J = 0;
    const double h = 1e-3;
    auto stage = [&](const Eigen::Vector4d& v) { return v.dot(Qk * v); };
    for (int i = 0; i < 40000; ++i) {  // 40 s, RK4 on the state with the cost as a fifth state
      const Eigen::Vector4d k1 = Ac * x, k2 = Ac * (x + 0.5 * h * k1), k3 = Ac * (x + 0.5 * h * k2),
                            k4 = Ac * (x + h * k3);
      J += h / 6.0 * (stage(x) + 2 * stage(x + 0.5 * h * k1) + 2 * stage(x + 0.5 * h * k2) + stage(x + h * k3));
      x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return J;
  };
  const Eigen::Vector4d x0(0.5, 0.1, 0.0, -0.2);
  const double J = cost(K, x0);
  CHECK(J == Approx(x0.dot(S * x0)).epsilon(1e-6));
  for (int i = 0; i < 4; ++i) {
    Eigen::RowVector4d G = K;
    G(i) *= 1.05;
    CHECK(cost(G, x0) > J);
  }
}

TEST_CASE("ballbot plant is the closed balancing loop of eq. 20-21", "[ballbot][models]") {
  const RobotModel& m = builtin_models().get("ballbot");
  const ModelParameters params = m.default_parameters();
  const auto plant = m.make_plant(params);
  const ModelParameters& p = params;
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  ballbot::open_loop_linearization(p, A, B);
  const Eigen::RowVector4d K = ballbot::balancing_gain(p);
  const ContinuousModel lin = plant->linearize();
  CHECK((lin.A - (A - B * K)).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((lin.B - B * K).cwiseAbs().maxCoeff() < 1e-12);
  // Finite differences, also away from θ = 0 (θ does not enter the dynamics) and with
  // the open-loop model's viscous friction on (it is part of the linearization).
  for (double theta0 : {0.0, 7.5}) {
    const Eigen::Vector4d x0(theta0, 0, 0, 0);
    const ContinuousModel num = linearize_numeric(*plant, x0, x0);
    CHECK((lin.A - num.A).cwiseAbs().maxCoeff() < 1e-5 * (1 + lin.A.cwiseAbs().maxCoeff()));
    CHECK((lin.B - num.B).cwiseAbs().maxCoeff() < 1e-5 * (1 + lin.B.cwiseAbs().maxCoeff()));
  }
  ModelParameters damped = params;
  damped.set("viscous_friction", 0.17);
  const auto dplant = m.make_plant(damped);
  const ContinuousModel dlin = dplant->linearize();
  const ContinuousModel dnum = linearize_numeric(*dplant, Eigen::Vector4d::Zero(), Eigen::Vector4d::Zero());
  CHECK((dlin.A - dnum.A).cwiseAbs().maxCoeff() < 1e-5 * (1 + dlin.A.cwiseAbs().maxCoeff()));
  CHECK((dlin.A - lin.A).cwiseAbs().maxCoeff() > 1e-3);  // friction changed the model (and K)
}

TEST_CASE("balancing torque saturates at the torque limit", "[ballbot]") {
  const Eigen::RowVector4d K(-1, -100, -2, -30);
  const Eigen::Vector4d x = Eigen::Vector4d::Zero();
  CHECK(ballbot::balancing_torque(K, 20.0, Eigen::Vector4d(0, 0.01, 0, 0), x) == Approx(-1.0));
  CHECK(ballbot::balancing_torque(K, 20.0, Eigen::Vector4d(0, 1.0, 0, 0), x) == -20.0);
  CHECK(ballbot::balancing_torque(K, 20.0, Eigen::Vector4d(0, -1.0, 0, 0), x) == 20.0);
  CHECK(ballbot::balancing_torque(K, 20.0, x, x) == 0.0);
}

TEST_CASE("hardware command path pieces: selector, gain and low-pass eq. 49", "[ballbot]") {
  const Eigen::Vector4d u_hat(3.0, 0.12, -1.0, 0.5);
  CHECK(ballbot::select_lean_command(u_hat) == 0.12);
  CHECK(ballbot::scale_mpc_command(0.12) == Approx(0.06));
  // Step response of the filter: y_n = 1 − (1 − β)^n from rest.
  const double beta = 0.2;
  double y = 0;
  for (int n = 1; n <= 10; ++n) {
    y = ballbot::low_pass_step(beta, 1.0, y);
    CHECK(y == Approx(1.0 - std::pow(1.0 - beta, n)));
  }
  CHECK(ballbot::low_pass_step(1.0, 0.7, 5.0) == 0.7);  // β = 1 passes the raw command
}

TEST_CASE("ballbot ramp session tracks 0.1 m/s within 5 cm after the approach", "[ballbot][sessions]") {
  const Run r = run_file("ballbot_ramp.yaml");
  const ModelParameters p = defaults();
  const Trace& tr = r.trace;
  INFO(metrics_table(r.metrics));
  CHECK(r.metrics.failed_solves == 0);
  CHECK(r.metrics.fallbacks == 0);
  CHECK(r.metrics.state_violations == 0);
  double worst_after = 0, worst_true_after = 0, max_phi = 0;
  const double settle = 3.0;  // the approach transient: rest → 0.1 m/s, starting 2 s after the ramp
  for (int k = 0; k < tr.steps(); ++k) {
    max_phi = std::max(max_phi, std::abs(tr.x(1, k)));
    if (tr.t(k) < settle) continue;
    const double e = p.get("ball_radius") * (tr.x(0, k) - tr.x_ref(0, k));
    worst_after = std::max(worst_after, std::abs(e));
    worst_true_after =
        std::max(worst_true_after, std::abs(e + p.get("ball_radius") * tr.x(1, k)));  // centre at r (θ + φ)
  }
  INFO("max |ball position error| after " << settle << " s: " << worst_after << " m (centre " << worst_true_after
                                          << " m), max |phi| " << max_phi << " rad");
  CHECK(worst_after < 0.05);
  CHECK(worst_true_after < 0.05);
  CHECK(max_phi < 0.3);
  // It is really moving with the ramp at the end: speed r θ̇ near 0.1 m/s.
  CHECK(p.get("ball_radius") * tr.x(2, tr.steps() - 1) == Approx(0.1).margin(0.01));
}

TEST_CASE("ballbot 2 m step settles without falling", "[ballbot][sessions]") {
  const Run r = run_file("ballbot_step.yaml");
  const ModelParameters p = defaults();
  const Trace& tr = r.trace;
  INFO(metrics_table(r.metrics));
  CHECK(r.metrics.failed_solves == 0);
  CHECK(r.metrics.fallbacks == 0);
  CHECK(r.metrics.state_violations == 0);
  double max_phi = 0;
  for (int k = 0; k < tr.steps(); ++k) max_phi = std::max(max_phi, std::abs(tr.x(1, k)));
  const int last = tr.steps() - 1;
  const double final_error = p.get("ball_radius") * std::abs(tr.x(0, last) - tr.x_ref(0, last));
  INFO("max |phi| " << max_phi << " rad, final position error " << final_error << " m");
  CHECK(max_phi < 0.3);  // far from falling (π/2) and inside the MPC's lean bound
  CHECK(final_error < 0.01);
  CHECK(std::abs(tr.x(1, last)) < 1e-3);  // upright at rest
  CHECK(std::abs(tr.x(2, last)) < 0.05);
}
