// Every registered model: analytic linearization against central finite differences.
#include <catch2/catch.hpp>

#include "mpc/error.hpp"
#include "mpc/robot_model.hpp"

using namespace mpc;

TEST_CASE("every model's linearization matches finite differences", "[models]") {
  const auto& reg = ModelRegistry::builtin();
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
  const RobotModel& model = ModelRegistry::builtin().get("tumbller");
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
  const auto& reg = ModelRegistry::builtin();
  CHECK(reg.find("nope") == nullptr);
  CHECK_THROWS_WITH(reg.get("nope"), Catch::Contains("model.name") && Catch::Contains("tumbller"));
  auto P = reg.get("tumbller").default_parameters();
  CHECK_THROWS_WITH(P.set("mass", 1.0), Catch::Contains("model.parameters.mass") && Catch::Contains("cart_mass"));
  CHECK_THROWS_AS(P.set("cart_mass", std::nan("")), InputError);
  P.set("cart_mass", 0.6);
  CHECK(P.get("cart_mass") == 0.6);
}
