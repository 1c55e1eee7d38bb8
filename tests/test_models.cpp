// Every registered model: analytic linearization against central finite differences.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"

using namespace mpc;

TEST_CASE("every model's linearization matches finite differences", "[models]") {
  const auto& reg = builtin_models();
  REQUIRE(!reg.names().empty());
  for (const auto& name : reg.names()) {
    INFO("model " << name);
    const RobotModel& model = reg.get(name);
    REQUIRE(static_cast<int>(model.state_units.size()) == model.nx());
    REQUIRE(static_cast<int>(model.input_units.size()) == model.nu());
    const ModelParameters params = model.default_parameters();
    for (const auto& p : params.items()) CHECK(!p.source.empty());
    const auto plant = model.make_plant(model.default_parameters());
    REQUIRE(plant->nx() == model.nx());
    const ContinuousModel lin = plant->linearize();
    const ContinuousModel num = linearize_numeric(*plant, plant->operating_state(), plant->operating_input());
    const double scale = 1.0 + lin.A.cwiseAbs().maxCoeff() + lin.B.cwiseAbs().maxCoeff();
    CHECK((lin.A - num.A).cwiseAbs().maxCoeff() < 1e-6 * scale);
    CHECK((lin.B - num.B).cwiseAbs().maxCoeff() < 1e-6 * scale);
    const Eigen::VectorXd c_lin = lin.c.size() ? lin.c : Eigen::VectorXd::Zero(model.nx());
    CHECK((c_lin - num.c).cwiseAbs().maxCoeff() < 1e-6 * scale);  // affine term at the operating point
    // The operating point is an equilibrium of the nonlinear dynamics where the model says so.
    Eigen::VectorXd f(model.nx());
    plant->dynamics(0.0, plant->operating_state(), plant->operating_input(), f);
    if (plant->operating_point_is_equilibrium()) CHECK(f.cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("Tumbller linearization has the cart-pole structure", "[models][tumbller]") {
  const RobotModel& model = builtin_models().get("tumbller");
  const auto P = model.default_parameters();
  const double M = P.get("cart_mass"), m = P.get("pendulum_mass"), I = P.get("pendulum_inertia"),
               l = P.get("com_distance"), g = P.get("gravity");
  const ContinuousModel lin = model.make_plant(P)->linearize();
  const double J = I + m * l * l, p = (M + m) * J - m * m * l * l;
  // Input gain of the ẍ row is (I + m l²)/p; unstable pole at sqrt(A(3,2)) when b = 0.
  CHECK(lin.B(1, 0) == Approx(J / p));
  CHECK(lin.B(3, 0) == Approx(-m * l / p));
  CHECK(lin.A(3, 2) == Approx((M + m) * m * g * l / p));
  CHECK(lin.A(3, 2) > 0);  // upright is unstable
}

TEST_CASE("model registry and parameters report bad names", "[models][bad-input]") {
  const auto& reg = builtin_models();
  CHECK(reg.find("nope") == nullptr);
  CHECK_THROWS_WITH(reg.get("nope"), Catch::Contains("model.name") && Catch::Contains("tumbller"));
  auto P = reg.get("tumbller").default_parameters();
  CHECK_THROWS_WITH(P.set("mass", 1.0), Catch::Contains("model.parameters.mass") && Catch::Contains("cart_mass"));
  CHECK_THROWS_AS(P.set("cart_mass", std::nan("")), InputError);
  P.set("cart_mass", 0.6);
  CHECK(P.get("cart_mass") == 0.6);
}

TEST_CASE("every model's simulation structure is consistent", "[models]") {
  const auto& reg = builtin_models();
  for (const auto& name : reg.names()) {
    INFO("model " << name);
    const RobotModel& model = reg.get(name);
    const auto plant = model.make_plant(model.default_parameters());
    REQUIRE(plant->sim_nx() >= plant->nx());
    REQUIRE(plant->actuator_min().size() == plant->actuator_nu());
    REQUIRE(plant->actuator_max().size() == plant->actuator_nu());
    CHECK((plant->actuator_min().array() < plant->actuator_max().array()).all());
    CHECK(plant->inner_period() >= 0);
    REQUIRE(plant->output_names().size() == plant->output_units().size());
    // The MPC state comes first in the simulation state.
    const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(plant->nx(), 0.01, 0.02 * plant->nx());
    Eigen::VectorXd xs(plant->sim_nx());
    plant->sim_state(x, xs);
    CHECK(xs.head(plant->nx()) == x);
    // Where the operating point is a rest point, the simulation plant rests there under its
    // inner loop at the operating input.
    if (!plant->operating_point_is_equilibrium()) continue;
    plant->sim_state(plant->operating_state(), xs);
    Eigen::VectorXd a(plant->actuator_nu()), f(plant->sim_nx());
    plant->inner_control(0.0, xs, plant->operating_input(), a);
    a = a.cwiseMax(plant->actuator_min()).cwiseMin(plant->actuator_max());
    plant->sim_dynamics(0.0, xs, a, f);
    CHECK(f.cwiseAbs().maxCoeff() < 1e-9);
    Eigen::VectorXd out(static_cast<int>(plant->output_names().size()));
    plant->outputs(0.0, xs, a, out);
    CHECK(out.allFinite());
  }
}

TEST_CASE("Tumbller motor voltage output V = R_r / (2 k_T) u", "[models][tumbller]") {
  const RobotModel& model = builtin_models().get("tumbller");
  auto P = model.default_parameters();
  const auto plant = model.make_plant(P);
  REQUIRE(plant->output_names() == std::vector<std::string>{"motor_voltage"});
  REQUIRE(plant->output_units() == std::vector<std::string>{"V"});
  Eigen::VectorXd out(1);
  const Eigen::VectorXd xs = Eigen::Vector4d(0.1, 0.2, 0.05, -0.3);
  plant->outputs(0.0, xs, Eigen::VectorXd::Constant(1, 1.0), out);
  const double per_newton = P.get("motor_resistance") / (2.0 * P.get("motor_force_constant"));
  CHECK(out(0) == Approx(per_newton));
  CHECK(out(0) == Approx(4.0 / 15.0));  // defaults R_r = 4 Ω, k_T = 7.5 N/A
  plant->outputs(0.0, xs, Eigen::VectorXd::Constant(1, -0.6), out);
  CHECK(out(0) == Approx(-0.6 * per_newton));  // linear, sign follows the force
  // Dimensional check: doubling the resistance doubles the voltage, doubling k_T halves it.
  P.set("motor_resistance", 8.0);
  P.set("motor_force_constant", 15.0);
  model.make_plant(P)->outputs(0.0, xs, Eigen::VectorXd::Constant(1, 1.0), out);
  CHECK(out(0) == Approx(per_newton));
}
