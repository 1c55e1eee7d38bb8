// Offscreen renders: an OSMesa backend, a few frames of the same drawing code as the
// window, then glReadPixels into a PNG.
#include "offscreen.hpp"

#include <imgui.h>

#include <algorithm>

#include "app.hpp"
#include "backend.hpp"
#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"
#include "mpc/session/build_scenario.hpp"
#include "panels.hpp"

namespace mpc::gui {

namespace {

/// Restores the previous (default) log sink when the render ends, however it ends.
struct LogSinkGuard {
  explicit LogSinkGuard(GuiState& s) { install_log_sink(s); }
  ~LogSinkGuard() { remove_log_sink(); }
  LogSinkGuard(const LogSinkGuard&) = delete;
  LogSinkGuard& operator=(const LogSinkGuard&) = delete;
};

/// The registered model whose state and input names match the trace (for axis units).
const RobotModel* robot_for(const Trace& trace) {
  const ModelRegistry& registry = builtin_models();
  for (const std::string& name : registry.names()) {
    const RobotModel* m = registry.find(name);
    if (m != nullptr && m->state_names == trace.state_names && m->input_names == trace.input_names) return m;
  }
  return nullptr;
}

template <typename DrawFrame>
void render_frames(const RenderOptions& opt, const std::string& png_path, DrawFrame&& draw) {
  std::unique_ptr<Backend> backend = make_osmesa_backend();
  BackendOptions bo;
  bo.width = opt.width;
  bo.height = opt.height;
  backend->init(bo);
  Image image;
  const int frames = std::max(opt.frames, 1);
  for (int f = 0; f < frames; ++f) {
    backend->new_frame();
    draw();
    backend->render();
    if (f == frames - 1) image = backend->read_pixels();
    backend->present();
  }
  backend->shutdown();
  write_png(image, png_path);
}

}  // namespace

void render_session_png(const Session& session, const std::string& png_path, const RenderOptions& opt) {
  GuiState state;
  init_gui_state(state, session);
  state.cursor_time = opt.cursor_time;
  LogSinkGuard sink(state);
  // Run once before any GL work so an invalid session fails with the engine's own error.
  refresh_run(state);
  if (!state.run) {
    build_scenario(session);  // rethrows the InputError naming the key path
    throw InputError("session", state.run_error.empty() ? "the run failed" : state.run_error);
  }
  render_frames(opt, png_path, [&] { draw_studio(state); });
}

void render_plots_png(const Trace& trace, const MpcProblem& problem, const std::string& png_path,
                      const RenderOptions& opt) {
  if (trace.steps() < 2) throw InputError(png_path, "the trace has fewer than two steps");
  GuiState state;
  state.cursor_time = opt.cursor_time >= 0 ? opt.cursor_time : 0.5 * (trace.t(0) + trace.t(trace.steps() - 1));
  render_frames(opt, png_path, [&] {
    const ImGuiIO& io = ImGui::GetIO();
    place_panel({ImVec2(0, 0), io.DisplaySize});
    ImGui::Begin("Closed-loop run", nullptr, kPanelFlags | ImGuiWindowFlags_NoTitleBar);
    ImGui::Text("Closed-loop run: %d steps, dt = %.4g s, N = %d", trace.steps(), trace.dt, trace.horizon);
    ImGui::SameLine();
    ImGui::TextDisabled("   prediction at t = %.2f s", trace.t(cursor_step(state, trace)));
    draw_plot_stack(state, trace, problem, robot_for(trace));
    ImGui::End();
  });
}

}  // namespace mpc::gui
