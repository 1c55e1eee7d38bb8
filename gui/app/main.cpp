// mpcstudio: the interactive tuning window.
//   mpcstudio [SESSION.yaml]                                 open the window
//   mpcstudio --screenshot out.png --frames 30 SESSION.yaml  render 30 frames, save, exit
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "app.hpp"
#include "backend_glfw.hpp"
#include "gui_state.hpp"
#include "mpc/error.hpp"
#include "mpc/session.hpp"

namespace {

/// The default session is looked up in the working directory first, then next to the
/// source tree the executable was built in (build*/gui/mpcstudio -> ../../sessions).
std::string resolve_session(const std::string& path, bool is_default) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!is_default || fs::exists(path, ec)) return path;
  fs::path dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  for (int up = 0; up < 4 && !ec && !dir.empty(); ++up, dir = dir.parent_path())
    if (fs::exists(dir / path, ec)) return (dir / path).string();
  return path;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"MPC Studio: tune a linear MPC on a closed-loop simulation"};
  const std::string default_session = "sessions/tumbller_sine.yaml";
  std::string session_path = default_session;
  std::string screenshot;
  int frames = 30, width = 1600, height = 1000;
  double cursor = -1.0, time_window = 0.0;
  cli.add_option("session", session_path, "Session file (YAML)")->capture_default_str();
  cli.add_option("--screenshot", screenshot, "Render --frames frames, save the window as PNG and exit");
  cli.add_option("--frames", frames, "Frames drawn before the screenshot")->capture_default_str()->check(CLI::Range(1, 100000));
  cli.add_option("--width", width, "Window width [px]")->capture_default_str()->check(CLI::Range(320, 8192));
  cli.add_option("--height", height, "Window height [px]")->capture_default_str()->check(CLI::Range(240, 8192));
  cli.add_option("--cursor", cursor, "Initial cursor time [s] (default: middle of the run)");
  cli.add_option("--time-window", time_window, "Visible time span around the cursor [s] (default: whole run)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(cli, argc, argv);

  try {
    const std::string path = resolve_session(session_path, session_path == default_session);
    mpc::gui::GuiState state;
    mpc::gui::init_gui_state(state, mpc::load_session(path), path);
    state.cursor_time = cursor;
    state.time_window = time_window;
    mpc::gui::install_log_sink(state);
    mpc::gui::add_log(state, mpc::LogLevel::info, "Loaded " + path);

    std::unique_ptr<mpc::gui::Backend> backend = mpc::gui::make_glfw_backend();
    mpc::gui::BackendOptions options;
    options.width = width;
    options.height = height;
    options.ignore_input = !screenshot.empty();
    options.title = "MPC Studio - " + (state.session.name.empty() ? path : state.session.name);
    backend->init(options);
    int frame = 0;
    while (!state.quit_requested && backend->new_frame()) {
      mpc::gui::draw_studio(state);
      backend->render();
      if (!screenshot.empty() && ++frame >= frames) {
        mpc::gui::write_png(backend->read_pixels(), screenshot);
        break;
      }
      backend->present();
    }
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
