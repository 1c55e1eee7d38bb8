// The metrics panel's iterations of the step at the cursor: traced on request from the shown
// run's session and solver, kept for that run and step, drawn as a table.
#include <catch2/catch.hpp>

#include "app.hpp"
#include "backend.hpp"
#include "gui_state.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

TEST_CASE("the iterations of a control step are traced for the shown run and drawn", "[gui][records]") {
  mpc::gui::GuiState state;
  mpc::gui::init_gui_state(state, mpc::load_session(mpc::test::source_path("sessions/drone_step.yaml")));
  std::unique_ptr<mpc::gui::Backend> backend = mpc::gui::make_osmesa_backend();
  backend->init({1400, 900, "test"});
  const auto frame = [&] {
    backend->new_frame();
    mpc::gui::draw_studio(state);
    backend->render();
    backend->present();
  };
  frame();
  REQUIRE(state.run != nullptr);
  const int step = 3;
  mpc::gui::trace_step_iterations(state, step);
  CHECK(state.iterations.error.empty());
  CHECK(state.iterations.revision == state.revision);
  CHECK(state.iterations.step == step);
  CHECK(state.iterations.traced.step == step);
  CHECK(state.iterations.traced.iterations == state.run->trace.iterations(step));
  CHECK(state.iterations.traced.records.size() >= 1);
  state.cursor_time = state.run->trace.t(step);
  frame();  // the table of the traced step

  // A step beyond the run is reported, not thrown.
  mpc::gui::trace_step_iterations(state, state.run->trace.steps() + 5);
  CHECK_FALSE(state.iterations.error.empty());
  frame();
  backend->shutdown();
}
