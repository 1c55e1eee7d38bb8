// The controller step and a whole closed-loop re-run allocate nothing after setup.
#include <catch2/catch.hpp>

#include "../session_fixtures.hpp"
#include "alloc_counter.hpp"
#include "mpc/session/build_scenario.hpp"

using namespace mpc;

TEST_CASE("MpcController::step allocates nothing after setup", "[alloc][controller]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  MpcController ctl(sc.problem, make_solver(sc.solver));
  const int nx = sc.problem.nx(), nu = sc.problem.nu(), N = sc.problem.horizon;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nx);
  Eigen::MatrixXd xr = Eigen::MatrixXd::Zero(nx, N + 1), ur = Eigen::MatrixXd::Zero(nu, N);
  xr.row(0).setConstant(0.2);
  ctl.step(x, xr, ur);  // first step (cold)
  test::AllocationCounter c;
  for (int k = 0; k < 50; ++k) {
    x(0) += 0.001;
    x(2) = 0.01 * std::sin(k);
    ctl.step(x, xr, ur);
  }
  CHECK(c.count() == 0);
  CHECK(is_success(ctl.last_step().status));
}

TEST_CASE("Simulator::run re-simulates without allocating", "[alloc][sim]") {
  Session s = test::tumbller_sine_session();
  s.simulation.duration = 2.0;
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  sim.run();
  test::AllocationCounter c;
  const Trace& tr = sim.run();
  CHECK(c.count() == 0);
  CHECK(tr.steps() == 200);
}

TEST_CASE("Simulator::run with the nonlinear plant allocates nothing", "[alloc][sim]") {
  Session s = test::tumbller_sine_session();
  s.simulation.duration = 1.0;
  s.simulation.plant = "nonlinear";
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  sim.run();
  test::AllocationCounter c;
  sim.run();
  CHECK(c.count() == 0);
}

#include "mpc/model/integrator.hpp"

TEST_CASE("integrators allocate nothing per call", "[alloc][integrator]") {
  const double w = 3.0;
  const OdeRhs f = [&](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
    d(0) = x(1);
    d(1) = -w * w * x(0);
  };
  Rk4 rk4(2);
  Rk45 rk45(2);
  Eigen::VectorXd x(2);
  x << 1, 0;
  rk45.integrate(f, 0, 0.1, x);
  test::AllocationCounter c;
  rk4.integrate(f, 0, 0.1, x, 10);
  for (int k = 1; k < 20; ++k) rk45.integrate(f, 0.1 * k, 0.1 * (k + 1), x);
  CHECK(c.count() == 0);
}

namespace {

/// The linearized cart-pole behind a discrete 2 ms inner loop (actuator = 2 · command, saturated
/// to ±0.5) with one extra simulation state and one output; nothing here allocates.
class InnerLoopPlant final : public mpc::Plant {
 public:
  explicit InnerLoopPlant(mpc::ContinuousModel cm) : cm_(std::move(cm)) {}
  int nx() const override { return 4; }
  int nu() const override { return 1; }
  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    xdot.noalias() = cm_.A * x;
    xdot.noalias() += cm_.B * u;
    xdot += cm_.c;
  }
  mpc::ContinuousModel linearize() const override { return cm_; }
  int sim_nx() const override { return 5; }
  double inner_period() const override { return 0.002; }
  void inner_control(double, const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>& command,
                     Eigen::Ref<Eigen::VectorXd> actuator) const override {
    actuator = 2.0 * command;
  }
  Eigen::VectorXd actuator_min() const override { return Eigen::VectorXd::Constant(1, -0.5); }
  Eigen::VectorXd actuator_max() const override { return Eigen::VectorXd::Constant(1, 0.5); }
  void sim_dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>& a,
                    Eigen::Ref<Eigen::VectorXd> xsdot) const override {
    xsdot.head(4).noalias() = cm_.A * xs.head(4);
    xsdot.head(4).noalias() += cm_.B * a;
    xsdot.head(4) += cm_.c;
    xsdot(4) = a(0);
  }
  std::vector<std::string> output_names() const override { return {"impulse"}; }
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>&,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    out(0) = xs(4);
  }

 private:
  mpc::ContinuousModel cm_;
};

class PlanesPlant final : public mpc::Plant {
 public:
  explicit PlanesPlant(std::shared_ptr<const mpc::Plant> p) : p_(std::move(p)) {}
  int nx() const override { return p_->nx(); }
  int nu() const override { return p_->nu(); }
  void dynamics(double t, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    p_->dynamics(t, x, u, xdot);
  }
  mpc::ContinuousModel linearize() const override { return p_->linearize(); }
  Eigen::VectorXd operating_input() const override { return p_->operating_input(); }
  std::vector<Subsystem> subsystems() const override {
    return {{"x plane", {0, 3, 7}, {1}}, {"y plane", {1, 4, 6}, {0}}, {"vertical", {2, 5}, {2}}};
  }

 private:
  std::shared_ptr<const mpc::Plant> p_;
};

}  // namespace

TEST_CASE("Simulator::run with noise, a Kalman filter, the pd fallback and an inner loop allocates nothing",
          "[alloc][sim]") {
  Session s = test::tumbller_sine_session();
  s.simulation.duration = 1.0;
  s.simulation.plant = "nonlinear";
  s.simulation.disturbance.input_offset = {0.01};
  s.simulation.disturbance.input_std = {0.02};
  s.simulation.disturbance.state_std = {1e-4, 1e-3, 1e-4, 1e-3};
  s.estimator.kind = "kf";
  s.estimator.measured = {"x", "theta"};
  s.estimator.measurement_noise = {0.01, 0.01};
  s.estimator.gate_probability = 0.999;
  s.controller.fallback.kind = "pd";
  s.controller.solver.admm.max_iter = 1;  // every solve stops at the limit: the pd law acts
  s.controller.solver.admm.check_interval = 1;
  s.controller.solver.admm.early_polish = false;  // (a first-check polish would solve it)
  Scenario sc = build_scenario(s);
  sc.plant = std::make_shared<InnerLoopPlant>(sc.continuous);
  Simulator sim(sc);
  REQUIRE(sim.inner_updates() == 5);
  sim.run();
  test::AllocationCounter c;
  const Trace& tr = sim.run();
  CHECK(c.count() == 0);
  CHECK(tr.fallback[10] == 1);
  CHECK(tr.x_hat.col(50) != tr.x.col(50));
}

TEST_CASE("Simulator::run with decoupled MPCs allocates nothing", "[alloc][sim]") {
  Session s = load_session(std::string(MPC_SOURCE_DIR) + "/sessions/drone_step.yaml");
  s.simulation.duration = 1.0;
  Scenario sc = build_scenario(s);
  sc.decoupled = true;
  sc.plant = std::make_shared<PlanesPlant>(sc.plant);
  Simulator sim(sc);
  REQUIRE(sim.decoupled() != nullptr);
  sim.run();
  test::AllocationCounter c;
  sim.run();
  CHECK(c.count() == 0);
}
