// mpcstudio: the interactive tuning window.
//   mpcstudio [SESSION.yaml]                                 open the window
//   mpcstudio --screenshot out.png --frames 30 SESSION.yaml  render 30 frames, save, exit
#include <CLI/CLI.hpp>
#include <iostream>

#include "app.hpp"
#include "backend_glfw.hpp"
#include "gui_state.hpp"
#include "mpc/common/error.hpp"
#include "mpc/session/session.hpp"
#include "session_catalog.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"MPC Studio: tune a linear MPC on a closed-loop simulation"};
  const std::string default_session = "sessions/tumbller_sine.yaml";
  std::string session_path = default_session;
  std::string screenshot;
  int frames = 30, width = 1600, height = 1000;
  double cursor = -1.0, time_window = 0.0;
  cli.add_option("session", session_path, "Session file (YAML)")->capture_default_str();
  cli.add_option("--screenshot", screenshot, "Render --frames frames, save the window as PNG and exit");
  cli.add_option("--frames", frames, "Frames drawn before the screenshot")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cli.add_option("--width", width, "Window width [px]")->capture_default_str()->check(CLI::Range(320, 8192));
  cli.add_option("--height", height, "Window height [px]")->capture_default_str()->check(CLI::Range(240, 8192));
  cli.add_option("--cursor", cursor, "Initial cursor time [s] (default: middle of the run)");
  cli.add_option("--time-window", time_window, "Visible time span around the cursor [s] (default: whole run)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(cli, argc, argv);

  try {
    // A relative path that does not exist here is looked up next to the shipped sessions/
    // (build*/gui/mpcstudio -> ../../sessions), so the default works from any directory.
    const std::string path = mpc::gui::resolve_session_path(session_path);
    mpc::gui::GuiState state;
    mpc::gui::init_gui_state(state, mpc::load_session(path), path);
    // Live tuning re-simulates on a worker thread; a screenshot waits for its run.
    state.async_runs = screenshot.empty();
    state.cursor_time = cursor;
    state.time_window = time_window;
    mpc::gui::install_log_sink(state);
    mpc::gui::add_log(state, mpc::LogLevel::info, "Loaded " + path);

    std::unique_ptr<mpc::gui::Backend> backend = mpc::gui::make_glfw_backend();
    mpc::gui::BackendOptions options;
    options.width = width;
    options.height = height;
    options.ignore_input = !screenshot.empty();
    options.title = mpc::gui::window_title(state);
    backend->init(options);
    std::string shown_title = options.title;
    int frame = 0;
    while (!state.quit_requested && backend->new_frame()) {
      mpc::gui::draw_studio(state);
      if (const std::string title = mpc::gui::window_title(state); title != shown_title) {
        backend->set_title(title);  // a session opened from the picker
        shown_title = title;
      }
      backend->render();
      if (!screenshot.empty() && ++frame >= frames) {
        mpc::gui::write_png(backend->read_pixels(), screenshot);
        break;
      }
      backend->present();
    }
    mpc::gui::finish_pending_run(state);
    backend->shutdown();
    mpc::gui::remove_log_sink();
    if (!screenshot.empty()) std::cout << "wrote " << screenshot << "\n";
    return 0;
  } catch (const mpc::InputError& e) {
    mpc::gui::remove_log_sink();
    std::cerr << "mpcstudio: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    mpc::gui::remove_log_sink();
    std::cerr << "mpcstudio: " << e.what() << "\n";
    return 1;
  }
}
