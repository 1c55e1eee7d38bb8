// GuiState helpers: initialisation, the log sink, and the re-simulation that runs before
// each frame is drawn.
#include "gui_state.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"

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
  ++state.epoch;  // a worker run of the previous session is discarded when it ends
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
  state.main_thread = std::this_thread::get_id();
  std::shared_ptr<LogInbox> inbox = state.log_inbox;
  set_log_sink([&state, inbox](LogLevel level, const std::string& message) {
    if (std::this_thread::get_id() == state.main_thread || !inbox) {
      add_log(state, level, message);
      return;
    }
    std::lock_guard<std::mutex> lock(inbox->mutex);
    inbox->pending.emplace_back(level, message);
  });
}

void remove_log_sink() { set_log_sink(nullptr); }

namespace {

/// The whole closed-loop run of `session` (throws what build_scenario / the simulator throw).
std::shared_ptr<StudioRun> simulate(const Session& session) {
  const auto start = std::chrono::steady_clock::now();
  auto run = std::make_shared<StudioRun>();
  Simulator sim(build_scenario(session));
  run->trace = sim.run();
  run->scenario = sim.scenario();
  run->metrics = compute_metrics(run->trace, run->scenario.problem);
  try {
    run->spectral_radius = unconstrained_spectral_radius(run->scenario.problem);
  } catch (const std::exception&) {
    run->spectral_radius = -1.0;
  }
  if (session.model_kind != "builtin") {
    try {
      run->model_report = check_model(run->scenario);
    } catch (const std::exception&) {
      run->model_report.reset();  // the run itself succeeded; the panel then shows no report
    }
  }
  run->simulate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return run;
}

void apply_success(GuiState& state, std::shared_ptr<StudioRun> run) {
  state.run = std::move(run);
  state.run_error.clear();
  ++state.revision;
}

void apply_failure(GuiState& state, const std::string& message) {
  if (message != state.run_error) add_log(state, LogLevel::error, message);
  state.run_error = message;
}

/// Applies a finished worker run. Returns true when it produced a new run.
bool collect(GuiState& state, bool wait) {
  if (!state.job) return false;
  if (!wait && state.job->result.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
  const std::shared_ptr<RunJob> job = std::move(state.job);
  state.job.reset();
  bool produced = false;
  try {
    std::shared_ptr<StudioRun> run = job->result.get();
    if (job->epoch == state.epoch) {
      apply_success(state, std::move(run));
      produced = true;
    }
  } catch (const std::exception& e) {
    if (job->epoch == state.epoch) apply_failure(state, e.what());
  }
  drain_log_inbox(state);
  return produced;
}

}  // namespace

bool run_pending(const GuiState& state) { return state.job != nullptr; }

void finish_pending_run(GuiState& state) { collect(state, true); }

void drain_log_inbox(GuiState& state) {
  if (!state.log_inbox) return;
  std::vector<std::pair<LogLevel, std::string>> pending;
  {
    std::lock_guard<std::mutex> lock(state.log_inbox->mutex);
    pending.swap(state.log_inbox->pending);
  }
  for (auto& [level, text] : pending) add_log(state, level, text);
}

bool refresh_run(GuiState& state) {
  const bool collected = collect(state, false);
  if (state.job) return collected;  // one run at a time; newer edits start when it ends
  std::string yaml;
  try {
    yaml = session_to_yaml(state.session);
  } catch (const std::exception& e) {
    yaml = std::string("# unprintable: ") + e.what();
  }
  if (yaml == state.simulated_yaml && (state.run || !state.run_error.empty())) return collected;
  state.simulated_yaml = yaml;
  ++state.attempts;
  if (state.async_runs) {
    auto job = std::make_shared<RunJob>();
    job->yaml = yaml;
    job->epoch = state.epoch;
    job->result = std::async(std::launch::async, [session = state.session] { return simulate(session); });
    state.job = std::move(job);
    return collected;
  }
  try {
    apply_success(state, simulate(state.session));
    return true;
  } catch (const std::exception& e) {
    apply_failure(state, e.what());
    return false;
  }
}

std::string window_title(const GuiState& state) {
  std::string what = state.session.name;
  if (what.empty()) what = state.session_path.empty() ? std::string("untitled session") : state.session_path;
  return "MPC Studio - " + what;
}

bool load_session_file(GuiState& state, const std::string& path) {
  try {
    Session s = load_session(path);
    init_gui_state(state, s, path);
    state.status = "Loaded " + path;
    state.status_error = false;
    add_log(state, LogLevel::info, state.status);
    return true;
  } catch (const std::exception& e) {
    state.status = std::string("Open failed: ") + e.what();
    state.status_error = true;
    add_log(state, LogLevel::error, state.status);
    return false;
  }
}

void refresh_catalog(GuiState& state, bool force) {
  if (state.catalog_scanned && !force) return;
  state.catalog_scanned = true;
  if (state.sessions_dir.empty()) state.sessions_dir = find_sessions_dir();
  state.catalog = group_sessions(scan_sessions(state.sessions_dir), builtin_models().names());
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

void trace_step_iterations(GuiState& state, int step) {
  state.iterations = StepIterations{};
  state.iterations.revision = state.revision;
  state.iterations.step = step;
  try {
    state.iterations.traced = trace_session_iterations(state.session, "", step, 1).front();
  } catch (const std::exception& e) {
    state.iterations.error = e.what();
  }
}

}  // namespace mpc::gui
