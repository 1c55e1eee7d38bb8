// GuiState helpers: initialisation, the log sink, and the re-simulation that runs before
// each frame is drawn.
#include "gui_state.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "mpc/error.hpp"

namespace mpc::gui {

namespace {
constexpr std::size_t kMaxLogEntries = 1000;
}  // namespace

const std::vector<std::string>& export_format_names() {
  static const std::vector<std::string> names = {"ros-yaml", "c-header", "json"};
  return names;
}

void init_gui_state(GuiState& state, const Session& session, const std::string& path) {
  state.session = session;
  state.loaded = session;
  state.session_path = path;
  state.run.reset();
  state.simulated_yaml.clear();
  state.run_error.clear();
  state.cursor_time = -1.0;
  std::string stem = path.empty() ? (session.name.empty() ? std::string("session") : session.name)
                                  : std::filesystem::path(path).stem().string();
  for (char& c : stem) {  // a file name from the session's name: "Tumbller sine" -> "tumbller_sine"
    const auto u = static_cast<unsigned char>(c);
    c = std::isalnum(u) || c == '-' || c == '.' ? static_cast<char>(std::tolower(u)) : '_';
  }
  // Written next to the store (working directory), not over the shipped sessions.
  state.save_path = stem + "_tuned.yaml";
  state.export_path = stem + "_ros.yaml";
  state.export_format = 0;
}

void add_log(GuiState& state, LogLevel level, const std::string& text) {
  if (state.log.size() >= kMaxLogEntries) {
    const std::size_t drop = state.log.size() - kMaxLogEntries + 1;
    state.log.erase(state.log.begin(), state.log.begin() + static_cast<std::ptrdiff_t>(drop));
    state.log_seen = state.log_seen > drop ? state.log_seen - drop : 0;
  }
  state.log.push_back({level, text, state.time});
}

void install_log_sink(GuiState& state) {
  set_log_sink([&state](LogLevel level, const std::string& message) { add_log(state, level, message); });
}

void remove_log_sink() { set_log_sink(nullptr); }

bool refresh_run(GuiState& state) {
  std::string yaml;
  try {
    yaml = session_to_yaml(state.session);
  } catch (const std::exception& e) {
    yaml = std::string("# unprintable: ") + e.what();
  }
  if (yaml == state.simulated_yaml && (state.run || !state.run_error.empty())) return false;
  state.simulated_yaml = yaml;
  ++state.attempts;
  const auto start = std::chrono::steady_clock::now();
  try {
    auto run = std::make_shared<StudioRun>();
    Simulator sim(build_scenario(state.session));
    run->trace = sim.run();
    run->scenario = sim.scenario();
    run->metrics = compute_metrics(run->trace, run->scenario.problem);
    try {
      run->spectral_radius = unconstrained_spectral_radius(run->scenario.problem);
    } catch (const std::exception&) {
      run->spectral_radius = -1.0;
    }
    run->simulate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    state.run = std::move(run);
    state.run_error.clear();
    ++state.revision;
    return true;
  } catch (const std::exception& e) {
    const std::string message = e.what();
    if (message != state.run_error) add_log(state, LogLevel::error, message);
    state.run_error = message;
    return false;
  }
}

int cursor_step(const GuiState& state, const Trace& trace) {
  const int steps = trace.steps();
  if (steps == 0) return 0;
  const double t0 = trace.t(0);
  const double dt = trace.dt > 0 ? trace.dt : (steps > 1 ? trace.t(1) - trace.t(0) : 1.0);
  const double k = std::round((state.cursor_time - t0) / dt);
  if (!std::isfinite(k)) return 0;
  return std::clamp(static_cast<int>(k), 0, steps - 1);
}

}  // namespace mpc::gui
