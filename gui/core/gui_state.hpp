#pragma once
// Everything the studio shows or edits between frames: the edited session, the last good
// closed-loop run, the time cursor, panel visibility, file paths and the message log.
// A plain struct with in-class defaults, so a test can drive it frame by frame and the
// panels keep no state of their own.
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "mpc/bench/iteration_trace.hpp"
#include "mpc/common/log.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/metrics.hpp"
#include "mpc/sim/model_check.hpp"
#include "mpc/sim/trace.hpp"
#include "plot.hpp"
#include "session_catalog.hpp"

namespace mpc::gui {

/// One line of the log panel.
struct LogEntry {
  LogLevel level = LogLevel::info;
  std::string text;
  double time = 0.0;  ///< [s] since the studio started
};

/// The last closed-loop run that succeeded, and what it was built from.
struct StudioRun {
  Scenario scenario;              ///< resolved session (problem, model, parameters)
  Trace trace;                    ///< the run, one column per control step
  Metrics metrics;                ///< compute_metrics(trace, scenario.problem)
  double spectral_radius = -1.0;  ///< unconstrained closed loop; ≥ 1 diverges, < 0 unknown
  double simulate_ms = 0.0;       ///< wall time of build_scenario + run + metrics [ms]
  /// check_model of the scenario, for models the session writes (the model section shows it);
  /// empty for the shipped robots, which keeps their re-simulation as fast as before.
  std::optional<ModelReport> model_report;
};

/// A re-simulation running on a worker thread (GuiState::async_runs).
struct RunJob {
  std::string yaml;  ///< session_to_yaml of the session being simulated
  int epoch = 0;     ///< GuiState::epoch when it started (a newer session discards it)
  std::future<std::shared_ptr<StudioRun>> result;
};

/// Messages the engine logs from a worker thread, moved into GuiState::log by the next frame.
struct LogInbox {
  std::mutex mutex;
  std::vector<std::pair<LogLevel, std::string>> pending;
};

/// The per-iteration record of one control step of the shown run (the metrics panel's
/// "Iterations" button), the step replayed with the run's solver.
struct StepIterations {
  int revision = -1;  ///< GuiState::revision of the run it belongs to (-1: none)
  int step = -1;      ///< the control step
  TracedStep traced;
  std::string error;  ///< why the step could not be traced ("" when traced)
};

/// Which panels and overlays are visible.
struct ViewFlags {
  bool tuning = true;
  bool plots = true;
  bool metrics = true;
  bool robot = true;
  bool log = true;
  bool prediction = true;  ///< predicted horizon at the cursor
  bool reference = true;
  bool bounds = true;
  bool estimate = false;  ///< x̂ next to x
};

struct GuiState {
  // Session being tuned.
  Session session;  ///< edited by the tuning panel
  Session loaded;   ///< as loaded from disk (for "Revert")
  std::string session_path;

  // Closed-loop run, refreshed whenever `session` differs from the one last simulated.
  std::shared_ptr<const StudioRun> run;            ///< last good run (null until one succeeds)
  std::string simulated_yaml;                      ///< session_to_yaml of the last attempted session
  std::string run_error;                           ///< message of the last failed attempt, "" when good
  int new_model_states = 2, new_model_inputs = 1;  ///< File > New model sizes
  std::string model_error;                         ///< why the last edit of a session-written model was refused
  int revision = 0;                                ///< +1 per successful re-simulation
  int attempts = 0;                                ///< +1 per attempt (good or not)
  int epoch = 0;                                   ///< +1 per loaded session (init_gui_state)
  /// Re-simulate on a worker thread and keep showing the last good run meanwhile (the window);
  /// false runs synchronously before the frame is drawn (tests, offscreen renders, screenshots).
  bool async_runs = false;
  std::shared_ptr<LogInbox> log_inbox = std::make_shared<LogInbox>();
  std::thread::id main_thread = std::this_thread::get_id();

  // Shipped sessions for the model and session pickers (scanned on first use).
  std::string sessions_dir;  ///< "" = find_sessions_dir()
  std::vector<ModelGroup> catalog;
  bool catalog_scanned = false;

  // Time cursor.
  double cursor_time = -1.0;  ///< [s]; < 0: middle of the run (resolved on the next frame)
  bool playing = false;       ///< advance the cursor in real time
  double play_speed = 1.0;    ///< playback rate (1 = real time)
  double time_window = 0.0;   ///< [s] visible span centred on the cursor; 0 = the whole run

  ViewFlags view;

  // Files.
  std::string store_path = "studio.db";
  std::string store_note;
  std::string save_path = "session_tuned.yaml";
  int export_format = 0;  ///< index into export_format_names()
  std::string export_path = "controller_ros.yaml";

  // Tuning helpers: the value a weight or bound had before it was switched off, keyed by
  // the widget's key path ("Q.2", "state_max.1"), restored when it is switched on again.
  std::map<std::string, double> parked;

  // Messages.
  std::vector<LogEntry> log;
  std::size_t log_seen = 0;  ///< entries already scrolled to in the log panel
  std::string status;        ///< last action's result, shown under the buttons
  bool status_error = false;

  double time = 0.0;  ///< [s] since the first frame
  int frame = 0;
  bool quit_requested = false;

  PlotScratch scratch;  ///< per-frame buffers reused by the plots

  StepIterations iterations;  ///< of a step of the shown run, traced on request

  /// The run in progress on the worker (declared last: destroyed first, waiting for the worker,
  /// while everything it may log into still exists).
  std::shared_ptr<RunJob> job;
};

/// Format names accepted by mpc::parse_export_format, in the combo's order.
const std::vector<std::string>& export_format_names();

/// Fresh state for a loaded session (`path` is shown and used for the default save path).
void init_gui_state(GuiState& state, const Session& session, const std::string& path = "");

/// The window title for the session being tuned: "MPC Studio - <session name>" (the file name
/// when the session has no name), so the title follows a session opened from the picker.
std::string window_title(const GuiState& state);

/// Appends to the log panel.
void add_log(GuiState& state, LogLevel level, const std::string& text);

/// Routes mpc::log messages into `state.log` until remove_log_sink() (or another sink).
void install_log_sink(GuiState& state);
void remove_log_sink();

/// Re-simulates if the edited session differs from the last attempted one. Returns true if
/// a new run was produced. A failure keeps the previous run and sets `run_error`.
/// With `async_runs` the run starts on a worker thread and a later call (the next frames)
/// picks it up; edits made meanwhile start one more run when it ends (the latest edit wins).
bool refresh_run(GuiState& state);

/// True while a worker run is in progress.
bool run_pending(const GuiState& state);

/// Waits for a worker run to end and applies it (no-op without one).
void finish_pending_run(GuiState& state);

/// Moves messages logged on the worker thread into `state.log`.
void drain_log_inbox(GuiState& state);

/// Loads a session file into the studio (as init_gui_state, keeping the log, view and catalog).
/// On failure the current session stays and the message goes to the status line and log.
bool load_session_file(GuiState& state, const std::string& path);

/// Scans the shipped sessions into `state.catalog` (again when `force`).
void refresh_catalog(GuiState& state, bool force = false);

/// Step index nearest to the cursor time (0 when there is no run).
int cursor_step(const GuiState& state, const Trace& trace);

/// Traces the iterations of control step `step` of the shown run into `state.iterations`
/// (re-simulates the session up to that step; a failure is kept as its error).
void trace_step_iterations(GuiState& state, int step);

}  // namespace mpc::gui
