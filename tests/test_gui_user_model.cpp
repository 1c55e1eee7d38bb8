// The studio with a model the session writes: the model section's edits rebuild the model and
// re-run, a refused edit keeps the last good run and says why, and every run carries the
// model's diagnostics.
#include <imgui.h>

#include <catch2/catch.hpp>

#include "app.hpp"
#include "backend.hpp"
#include "gui_state.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

namespace {

struct Studio {
  mpc::gui::GuiState state;
  std::unique_ptr<mpc::gui::Backend> backend = mpc::gui::make_osmesa_backend();
  explicit Studio(const char* session) {
    mpc::gui::init_gui_state(state, mpc::load_session(mpc::test::source_path(session)));
    backend->init({1400, 900, "test"});
  }
  ~Studio() { backend->shutdown(); }
  void frame() {
    backend->new_frame();
    mpc::gui::draw_studio(state);
    backend->render();
    backend->present();
  }
};

}  // namespace

TEST_CASE("editing a session-written linear model re-runs on the edited matrices", "[gui][user-model]") {
  Studio s("sessions/dc_motor_servo.yaml");
  s.frame();
  REQUIRE(s.state.run != nullptr);
  REQUIRE(s.state.run->model_report.has_value());
  CHECK(s.state.run->model_report->controllability_rank == 3);
  CHECK(s.state.run->trace.output_units == std::vector<std::string>{"rad"});
  const double rmse_before = s.state.run->metrics.rmse(0);

  // What an entry of the A grid does: the value changes, the model is rebuilt from the spec.
  s.state.session.linear_model.A.value(1, 1) = -30.0;  // three times the friction
  s.state.session.user_model.reset();
  s.frame();
  CHECK(s.state.revision == 2);
  CHECK(s.state.run->scenario.continuous.A(1, 1) == -30.0);
  CHECK(s.state.run->metrics.rmse(0) != Approx(rmse_before));

  // A refused edit (B loses a row): the message names the key, the last good run stays.
  const auto good = s.state.run;
  s.state.session.linear_model.B.value.conservativeResize(2, 1);
  s.state.session.user_model.reset();
  s.frame();
  CHECK(s.state.run == good);
  CHECK_THAT(s.state.run_error, Catch::Matchers::Contains("model.B"));
}

TEST_CASE("editing an equation re-runs, a typo names the equation", "[gui][user-model]") {
  Studio s("sessions/arm2_equations.yaml");
  s.frame();
  REQUIRE(s.state.run != nullptr);
  CHECK(s.state.run->model_report.has_value());
  std::string& q1_dot = s.state.session.nonlinear_model.dynamics[2];
  q1_dot = q1_dot.substr(0, q1_dot.size() - 1) + "+)";  // an unfinished expression
  s.state.session.user_model.reset();
  s.frame();
  CHECK_THAT(s.state.run_error, Catch::Matchers::Contains("model.dynamics.q1_dot"));
}

TEST_CASE("shipped robots keep their runs free of the model report", "[gui][user-model]") {
  Studio s("sessions/tumbller_sine.yaml");
  s.frame();
  REQUIRE(s.state.run != nullptr);
  CHECK_FALSE(s.state.run->model_report.has_value());
}
