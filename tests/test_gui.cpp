// GUI: min/max decimation, offscreen (OSMesa) renders of the studio and of the plots, the
// studio frame re-simulating when the edited session changes (also on a worker thread), the
// session catalog behind the pickers, reference-kind probing, and the per-model robot views.
#include <imgui.h>
#include <stb_image.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include "app.hpp"
#include "backend.hpp"
#include "gui_state.hpp"
#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/models/builtin.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/session/store.hpp"
#include "offscreen.hpp"
#include "panels.hpp"
#include "plot.hpp"
#include "reference_edit.hpp"
#include "robot_view.hpp"
#include "session_catalog.hpp"
#include "test_helpers.hpp"

namespace {

struct Png {
  int width = 0, height = 0;
  std::vector<unsigned char> rgba;
};

Png load_png(const std::string& path) {
  Png png;
  int channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &png.width, &png.height, &channels, 4);
  REQUIRE(data != nullptr);
  png.rgba.assign(data, data + static_cast<std::size_t>(png.width) * static_cast<std::size_t>(png.height) * 4);
  stbi_image_free(data);
  return png;
}

std::size_t distinct_colors(const Png& png) {
  std::set<unsigned> colors;
  for (std::size_t i = 0; i + 3 < png.rgba.size(); i += 4)
    colors.insert(static_cast<unsigned>(png.rgba[i]) << 16 | static_cast<unsigned>(png.rgba[i + 1]) << 8 |
                  png.rgba[i + 2]);
  return colors.size();
}

/// Strongly red pixels (the dashed bound lines).
std::size_t reddish_pixels(const Png& png) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < png.rgba.size(); i += 4)
    if (png.rgba[i] > 150 && png.rgba[i + 1] < 110 && png.rgba[i + 2] < 110 && png.rgba[i] > 2 * png.rgba[i + 1]) ++n;
  return n;
}

/// Pixels within `tol` (per channel) of an ImGui color.
std::size_t pixels_near(const Png& png, ImU32 color, int tol = 12) {
  const int r = static_cast<int>((color >> IM_COL32_R_SHIFT) & 0xFF),
            g = static_cast<int>((color >> IM_COL32_G_SHIFT) & 0xFF),
            b = static_cast<int>((color >> IM_COL32_B_SHIFT) & 0xFF);
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < png.rgba.size(); i += 4)
    if (std::abs(png.rgba[i] - r) <= tol && std::abs(png.rgba[i + 1] - g) <= tol &&
        std::abs(png.rgba[i + 2] - b) <= tol)
      ++n;
  return n;
}

std::string temp_png(const char* name) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove(p);
  return p.string();
}

mpc::Session default_session() { return mpc::load_session(mpc::test::source_path("sessions/tumbller_sine.yaml")); }

}  // namespace

TEST_CASE("decimation keeps each column's extremes, at most two points per column", "[gui]") {
  const int n = 100000, columns = 500;
  std::vector<double> x(n), y(n);
  for (int i = 0; i < n; ++i) {
    x[static_cast<std::size_t>(i)] = i * 1e-3;
    y[static_cast<std::size_t>(i)] = std::sin(i * 7e-4) + 0.1 * std::sin(i * 1.3);
  }
  y[12345] = 5.0;  // spikes a plain subsampling would miss
  y[67890] = -4.0;
  const mpc::gui::StridedSpan xs{x.data(), n, 1}, ys{y.data(), n, 1};
  std::vector<mpc::gui::PlotPoint> out;
  mpc::gui::decimate_min_max(xs, ys, x.front(), x.back(), columns, out);

  REQUIRE(out.size() <= static_cast<std::size_t>(2 * columns));
  std::vector<int> per_column(columns, 0);
  const double span = x.back() - x.front();
  for (const auto& p : out) {
    const int c = std::min(static_cast<int>((p.x - x.front()) / span * columns), columns - 1);
    ++per_column[static_cast<std::size_t>(c)];
  }
  CHECK(*std::max_element(per_column.begin(), per_column.end()) <= 2);
  CHECK(*std::min_element(per_column.begin(), per_column.end()) >= 1);
  const auto [lo, hi] = std::minmax_element(out.begin(), out.end(), [](auto& a, auto& b) { return a.y < b.y; });
  CHECK(lo->y == -4.0);
  CHECK(hi->y == 5.0);
  CHECK(std::is_sorted(out.begin(), out.end(), [](auto& a, auto& b) { return a.x < b.x; }));

  // A strided row of a column-major matrix (as the plots read Eigen storage in place).
  Eigen::MatrixXd m(3, 1000);
  for (int k = 0; k < 1000; ++k) m.col(k) << k, -k, 0.5 * k;
  mpc::gui::decimate_min_max({m.data(), 1000, 3}, {m.data() + 1, 1000, 3}, 0.0, 999.0, 100, out);
  CHECK(out.size() <= 200);
  CHECK(out.front().y == 0.0);
  CHECK(out.back().y == -999.0);
}

TEST_CASE("nice ticks cover the range in steps of 1, 2 or 5", "[gui]") {
  const auto t = mpc::gui::nice_ticks(-0.23, 0.41, 5);
  REQUIRE(t.size() >= 3);
  CHECK(t.front() >= -0.23);
  CHECK(t.back() <= 0.41);
  CHECK(std::abs((t[1] - t[0]) - 0.1) < 1e-12);
  double lo = 2.0, hi = 2.0;
  mpc::gui::pad_range(lo, hi);
  CHECK(lo < 2.0);
  CHECK(hi > 2.0);
}

TEST_CASE("render_session_png draws the studio into a PNG of the requested size", "[gui]") {
  const std::string path = temp_png("mpcstudio_test_session.png");
  mpc::gui::RenderOptions opt;
  opt.width = 1280;
  opt.height = 800;
  opt.frames = 2;
  mpc::gui::render_session_png(default_session(), path, opt);
  REQUIRE(std::filesystem::exists(path));
  const Png png = load_png(path);
  CHECK(png.width == 1280);
  CHECK(png.height == 800);
  CHECK(distinct_colors(png) > 200);
  CHECK(pixels_near(png, mpc::gui::colors::series(0)) > 200);  // the x state's line
  CHECK(pixels_near(png, mpc::gui::colors::kCursor) > 50);     // the time cursor
}

TEST_CASE("render_plots_png draws the plots of a finished run", "[gui]") {
  const mpc::Session session = default_session();
  const mpc::Scenario scenario = mpc::build_scenario(session);
  mpc::Simulator sim(scenario);
  const mpc::Trace& trace = sim.run();
  const std::string path = temp_png("mpcstudio_test_plots.png");
  mpc::gui::RenderOptions opt;
  opt.width = 900;
  opt.height = 700;
  opt.cursor_time = 2.0;
  mpc::gui::render_plots_png(trace, sim.scenario().problem, path, opt);
  const Png png = load_png(path);
  CHECK(png.width == 900);
  CHECK(png.height == 700);
  CHECK(distinct_colors(png) > 100);
  for (int i = 0; i < trace.nx + trace.nu; ++i) CHECK(pixels_near(png, mpc::gui::colors::series(i)) > 100);
  CHECK(reddish_pixels(png) > 300);  // dashed bounds of x_dot and F
}

TEST_CASE("offscreen renders report bad input", "[gui]") {
  mpc::Session bad = default_session();
  bad.controller.Q = Eigen::MatrixXd::Identity(3, 3);
  CHECK_THROWS_AS(mpc::gui::render_session_png(bad, temp_png("mpcstudio_bad.png")), mpc::InputError);
  CHECK_FALSE(std::filesystem::exists(std::filesystem::temp_directory_path() / "mpcstudio_bad.png"));
  try {
    mpc::gui::render_session_png(default_session(), "/nonexistent-dir/x.png", {320, 240, 1, -1});
    FAIL("expected an InputError");
  } catch (const mpc::InputError& e) {
    CHECK(std::string(e.what()).find("/nonexistent-dir/x.png") != std::string::npos);
  }
}

TEST_CASE("a PNG that cannot be written leaves no partial file and an old one as it was", "[gui]") {
  mpc::test::TempDir dir("mpcstudio_png");
  mpc::gui::Image image;
  image.width = image.height = 96;
  std::mt19937 rng(7);
  for (int i = 0; i < image.width * image.height * 4; ++i) image.rgba.push_back(static_cast<unsigned char>(rng()));
  const std::string path = dir.file("plot.png");
  mpc::write_file_atomic(path, "old");

  std::string error;
  try {
    const mpc::test::FileSizeLimit limit(4096);  // fails part-way through the PNG (random pixels: ~37 KB)
    mpc::gui::write_png(image, path);
  } catch (const mpc::InputError& e) {
    error = e.what();
  }
  CHECK(error == path + ": cannot write (writing): File too large");
  CHECK(mpc::read_file(path) == "old");
  CHECK(std::distance(std::filesystem::directory_iterator(dir.path), {}) == 1);  // no temporary left

  CHECK_THROWS_WITH(mpc::gui::write_png(image, dir.file("missing/plot.png")),
                    dir.file("missing/plot.png") +
                        ": cannot write (creating a temporary file in the same folder): No such file or directory");
  CHECK_FALSE(std::filesystem::exists(dir.path / "missing"));

  mpc::gui::write_png(image, path);
  const Png png = load_png(path);
  CHECK(png.width == 96);
  CHECK(png.height == 96);
}

TEST_CASE("draw_studio re-simulates when a weight changes and keeps the last good run on bad input", "[gui]") {
  mpc::gui::GuiState state;
  mpc::gui::init_gui_state(state, default_session());
  std::unique_ptr<mpc::gui::Backend> backend = mpc::gui::make_osmesa_backend();
  backend->init({1400, 900, "test"});
  std::size_t max_vertices = 0;
  const auto frame = [&] {
    backend->new_frame();
    mpc::gui::draw_studio(state);
    backend->render();
    const ImDrawData* dd = ImGui::GetDrawData();
    for (int i = 0; i < dd->CmdListsCount; ++i)
      max_vertices = std::max(max_vertices, static_cast<std::size_t>(dd->CmdLists[i]->VtxBuffer.Size));
    backend->present();
  };

  frame();
  REQUIRE(state.run != nullptr);
  CHECK(state.revision == 1);
  CHECK(state.cursor_time > 0.0);
  frame();
  CHECK(state.revision == 1);  // unchanged session: no re-simulation
  const double rmse_before = state.run->metrics.rmse(0);

  state.session.controller.Q(0, 0) *= 0.01;  // what the tuning slider does
  frame();
  CHECK(state.revision == 2);
  CHECK(state.run->metrics.rmse(0) != Approx(rmse_before));
  CHECK(state.run->scenario.problem.Q(0, 0) == Approx(state.session.controller.Q(0, 0)));

  // An invalid edit: the message is kept, the last good run stays on screen.
  const auto good = state.run;
  state.session.controller.horizon = 0;
  frame();
  CHECK(state.revision == 2);
  CHECK_FALSE(state.run_error.empty());
  CHECK(state.run == good);
  CHECK(std::any_of(state.log.begin(), state.log.end(),
                    [](const mpc::gui::LogEntry& e) { return e.level == mpc::LogLevel::error; }));
  state.session.controller.horizon = 20;
  frame();
  CHECK(state.revision == 3);
  CHECK(state.run_error.empty());

  // Zoomed to one second around the cursor, all overlays on.
  state.time_window = 1.0;
  state.view.estimate = true;
  frame();
  backend->shutdown();
  CHECK(max_vertices > 0);
  CHECK(max_vertices < 40000);  // far below the 65,536 a 16-bit-index draw list can address
}

TEST_CASE("studio actions save to the store, save the session and export", "[gui]") {
  const auto dir = std::filesystem::temp_directory_path() / "mpcstudio_gui_actions";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  mpc::gui::GuiState state;
  mpc::gui::init_gui_state(state, default_session(), "sessions/tumbller_sine.yaml");
  CHECK(state.save_path == "tumbller_sine_tuned.yaml");
  state.store_path = (dir / "studio.db").string();
  state.save_path = (dir / "tuned.yaml").string();
  state.session.controller.R(0, 0) = 0.5;
  mpc::gui::install_log_sink(state);

  mpc::gui::action_save_to_store(state);
  CHECK_FALSE(state.status_error);
  {
    mpc::SessionStore store(state.store_path);
    const auto revs = store.revisions(state.session.name);
    REQUIRE(revs.size() == 1);
    CHECK(store.runs(revs[0].id).size() == 1);
    CHECK(mpc::parse_session(revs[0].yaml).controller.R(0, 0) == Approx(0.5));
  }

  mpc::gui::action_save_session(state);
  CHECK_FALSE(state.status_error);
  CHECK(mpc::load_session(state.save_path).controller.R(0, 0) == Approx(0.5));

  for (int f = 0; f < 3; ++f) {
    state.export_format = f;
    state.export_path = (dir / ("controller" + std::to_string(f))).string();
    mpc::gui::action_export(state);
    INFO(state.status);
    CHECK_FALSE(state.status_error);
    CHECK(std::filesystem::file_size(state.export_path) > 100);
  }

  // Failures are reported, not thrown, and the run stays.
  state.export_path = (dir / "missing-folder" / "x.h").string();
  mpc::gui::action_export(state);
  CHECK(state.status_error);
  state.session.controller.R = Eigen::MatrixXd::Identity(2, 2);  // wrong size
  mpc::gui::action_save_to_store(state);
  CHECK(state.status_error);
  CHECK(state.run != nullptr);
  mpc::gui::remove_log_sink();
  CHECK(state.log.size() >= 6);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Model and session pickers, per-model tuning, robot views
// ---------------------------------------------------------------------------------------------

namespace {

/// Every registered model whose default session is shipped in sessions/.
std::vector<std::pair<std::string, std::string>> shipped_default_sessions() {
  std::vector<std::pair<std::string, std::string>> out;
  const mpc::ModelRegistry& reg = mpc::builtin_models();
  for (const std::string& name : reg.names()) {
    const mpc::RobotModel* m = reg.find(name);
    const std::string path = mpc::test::source_path("sessions/" + m->default_session);
    if (!m->default_session.empty() && std::filesystem::exists(path)) out.emplace_back(name, path);
  }
  return out;
}

/// Pixels inside [x0, x1) x [y0, y1) that differ from both the panel background and the plot
/// background by more than `tol` per channel.
std::size_t drawn_pixels(const Png& png, int x0, int y0, int x1, int y1, int tol = 18) {
  std::size_t n = 0;
  const ImU32 bg = mpc::gui::colors::kPlotBg;
  const int br = static_cast<int>((bg >> IM_COL32_R_SHIFT) & 0xFF),
            bgc = static_cast<int>((bg >> IM_COL32_G_SHIFT) & 0xFF),
            bb = static_cast<int>((bg >> IM_COL32_B_SHIFT) & 0xFF);
  const auto at = [&](int x, int y) { return &png.rgba[(static_cast<std::size_t>(y) * png.width + x) * 4]; };
  // The window background: sampled at the robot panel's left edge, below its title.
  const unsigned char* wb = at(x0 + 2, y0 + 1);
  for (int y = std::max(y0, 0); y < std::min(y1, png.height); ++y)
    for (int x = std::max(x0, 0); x < std::min(x1, png.width); ++x) {
      const unsigned char* p = at(x, y);
      const bool is_plot_bg = std::abs(p[0] - br) <= tol && std::abs(p[1] - bgc) <= tol && std::abs(p[2] - bb) <= tol;
      const bool is_win_bg =
          std::abs(p[0] - wb[0]) <= tol && std::abs(p[1] - wb[1]) <= tol && std::abs(p[2] - wb[2]) <= tol;
      if (!is_plot_bg && !is_win_bg) ++n;
    }
  return n;
}

}  // namespace

TEST_CASE("shipped sessions are grouped by the model they run, with each model's default", "[gui][catalog]") {
  const std::string dir = mpc::test::source_path("sessions");
  const std::vector<mpc::gui::SessionEntry> entries = mpc::gui::scan_sessions(dir);
  REQUIRE(entries.size() >= 4);
  const std::vector<std::string> models = mpc::builtin_models().names();
  const std::vector<mpc::gui::ModelGroup> groups = mpc::gui::group_sessions(entries, models);
  REQUIRE(groups.size() >= models.size());
  for (std::size_t i = 0; i < models.size(); ++i) CHECK(groups[i].model == models[i]);  // registry order

  std::size_t listed = 0;
  for (const auto& g : groups) {
    listed += g.sessions.size();
    CHECK(std::is_sorted(g.sessions.begin(), g.sessions.end(),
                         [](const auto& a, const auto& b) { return a.file < b.file; }));
    for (const auto& e : g.sessions) {
      if (!g.model.empty()) CHECK(e.model == g.model);
      if (e.error.empty() && !g.model.empty()) CHECK(mpc::load_session(e.path).model == g.model);
    }
    if (g.default_index >= 0) CHECK(g.sessions[static_cast<std::size_t>(g.default_index)].file == g.default_file);
  }
  CHECK(listed == entries.size());  // every file in exactly one group
  const auto group = [&](const std::string& m) -> const mpc::gui::ModelGroup& {
    const auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.model == m; });
    REQUIRE(it != groups.end());
    return *it;
  };
  const auto files = [](const mpc::gui::ModelGroup& g) {
    std::set<std::string> f;
    for (const auto& e : g.sessions) f.insert(e.file);
    return f;
  };
  CHECK(files(group("tumbller")).count("tumbller_sine.yaml") == 1);
  CHECK(files(group("quadrotor")).count("drone_step.yaml") == 1);
  CHECK(files(group("ballbot")).count("ballbot_ramp.yaml") == 1);
  CHECK(files(group("ballbot")).count("ballbot_step.yaml") == 1);
  CHECK(group("tumbller").default_index >= 0);
  CHECK(group("ballbot").sessions[static_cast<std::size_t>(group("ballbot").default_index)].file ==
        "ballbot_step.yaml");

  // Sessions of a model nobody registered go to one trailing "other" group.
  std::vector<mpc::gui::SessionEntry> fake = {{"a/z.yaml", "z.yaml", "Z", "tumbller", "", ""},
                                              {"a/w.yaml", "w.yaml", "W", "hovercraft", "", "unknown model"},
                                              {"a/b.yaml", "b.yaml", "B", "tumbller", "", ""}};
  const auto g2 = mpc::gui::group_sessions(fake, {"tumbller", "quadrotor"});
  REQUIRE(g2.size() == 3);
  CHECK(g2[0].sessions.size() == 2);
  CHECK(g2[0].sessions[0].file == "b.yaml");
  CHECK(g2[1].sessions.empty());
  CHECK(g2[2].model.empty());
  REQUIRE(g2[2].sessions.size() == 1);
  CHECK(g2[2].sessions[0].model == "hovercraft");
  int index = -1;
  CHECK(mpc::gui::find_group_of(groups, dir + "/drone_step.yaml", &index) >= 0);
  CHECK(index >= 0);
  CHECK(mpc::gui::find_group_of(groups, "/nowhere/x.yaml") == -1);

  // The sessions folder is found from an executable inside the build tree.
  const std::string exe = std::string(MPC_BINARY_DIR) + "/gui/mpcstudio";
  const std::string found = mpc::gui::find_sessions_dir(exe);
  REQUIRE_FALSE(found.empty());
  CHECK(std::filesystem::exists(std::filesystem::path(found) / "tumbller_sine.yaml"));
  CHECK(std::filesystem::exists(mpc::gui::resolve_session_path("sessions/drone_step.yaml", exe)));
  CHECK(mpc::gui::scan_sessions("/nonexistent-folder").empty());
}

TEST_CASE("a session file the engine refuses is listed with its name, model and the reason", "[gui][catalog]") {
  const auto dir = std::filesystem::temp_directory_path() / "mpcstudio_gui_catalog";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto write = [&](const char* file, const std::string& text) {
    mpc::write_file_atomic((dir / file).string(), text);
  };
  write("hover.yaml", "name: Hover\nmodel: {name: hovercraft}\ncontroller: {dt: 0.01}\n");
  write("bare.yaml", "model: tumbller\n");
  write("broken.yaml", "model: [\n");
  const std::vector<mpc::gui::SessionEntry> entries = mpc::gui::scan_sessions(dir.string());
  REQUIRE(entries.size() == 3);
  CHECK(entries[0].file == "bare.yaml");
  CHECK(entries[0].model == "tumbller");  // a bare model name still groups the file
  CHECK(entries[1].file == "broken.yaml");
  CHECK(entries[1].model.empty());
  CHECK(entries[1].name == "broken");  // the file stem
  CHECK(entries[2].file == "hover.yaml");
  CHECK(entries[2].model == "hovercraft");
  CHECK(entries[2].name == "hover");
  for (const auto& e : entries) CHECK_FALSE(e.error.empty());
  CHECK_THAT(entries[2].error, Catch::Matchers::Contains("model.name"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("an installed executable finds the installed sessions folder", "[gui][catalog]") {
  // <prefix>/bin/mpcstudio and <prefix>/share/mpcstudio/sessions, as `cmake --install` lays them
  // out; run from a folder without sessions/ of its own.
  namespace fs = std::filesystem;
  const fs::path prefix = fs::path(MPC_BINARY_DIR) / "tests" / "install_layout";
  const fs::path sessions = prefix / "share" / "mpcstudio" / "sessions";
  fs::remove_all(prefix);
  fs::create_directories(prefix / "bin");
  fs::create_directories(sessions);
  fs::copy_file(mpc::test::source_path("sessions/drone_step.yaml"), sessions / "drone_step.yaml");
  const std::string exe = (prefix / "bin" / "mpcstudio").string();
  const fs::path cwd = fs::current_path();
  fs::current_path(prefix);
  const std::string found = mpc::gui::find_sessions_dir(exe);
  const std::string resolved = mpc::gui::resolve_session_path("sessions/drone_step.yaml", exe);
  fs::current_path(cwd);
  CHECK(found == sessions.string());
  CHECK(resolved == (sessions / "drone_step.yaml").string());
}

TEST_CASE("loading a session from the picker resets the run; a bad file keeps the current one", "[gui][catalog]") {
  mpc::gui::GuiState state;
  mpc::gui::init_gui_state(state, default_session(), "sessions/tumbller_sine.yaml");
  mpc::gui::refresh_run(state);
  REQUIRE(state.run != nullptr);
  const int epoch = state.epoch;
  const std::string first_title = mpc::gui::window_title(state);
  CHECK(first_title.find(state.session.name) != std::string::npos);
  REQUIRE(mpc::gui::load_session_file(state, mpc::test::source_path("sessions/drone_step.yaml")));
  CHECK(state.session.model == "quadrotor");
  CHECK(state.loaded.model == "quadrotor");
  CHECK(mpc::gui::window_title(state) != first_title);  // the title follows the opened session
  CHECK(mpc::gui::window_title(state).find(state.session.name) != std::string::npos);
  CHECK(state.run == nullptr);
  CHECK(state.epoch == epoch + 1);
  CHECK(mpc::gui::refresh_run(state));
  REQUIRE(state.run != nullptr);
  CHECK(state.run->trace.nx == 8);
  CHECK_FALSE(mpc::gui::load_session_file(state, "/nonexistent/session.yaml"));
  CHECK(state.status_error);
  CHECK(state.session.model == "quadrotor");
  CHECK(state.run != nullptr);
}

TEST_CASE("re-simulation on a worker thread shows the last good run until the new one is ready", "[gui][async]") {
  mpc::gui::GuiState state;
  mpc::gui::init_gui_state(state, default_session());
  state.async_runs = true;
  mpc::gui::install_log_sink(state);
  CHECK_FALSE(mpc::gui::refresh_run(state));  // started, not finished
  CHECK(mpc::gui::run_pending(state));
  mpc::gui::finish_pending_run(state);
  CHECK_FALSE(mpc::gui::run_pending(state));
  REQUIRE(state.run != nullptr);
  CHECK(state.revision == 1);
  const auto first = state.run;
  state.session.controller.R(0, 0) = 0.5;
  mpc::gui::refresh_run(state);
  CHECK(state.run == first);               // still shown while the worker runs
  state.session.controller.R(0, 0) = 0.7;  // edited again meanwhile: runs after the current one
  mpc::gui::refresh_run(state);
  mpc::gui::finish_pending_run(state);
  mpc::gui::refresh_run(state);
  mpc::gui::finish_pending_run(state);
  CHECK(state.run->scenario.problem.R(0, 0) == Approx(0.7));
  CHECK(state.revision == 3);
  // A session loaded while a run is in progress discards that run.
  state.session.controller.R(0, 0) = 0.9;
  mpc::gui::refresh_run(state);
  REQUIRE(mpc::gui::run_pending(state));
  REQUIRE(mpc::gui::load_session_file(state, mpc::test::source_path("sessions/drone_step.yaml")));
  mpc::gui::finish_pending_run(state);
  CHECK(state.run == nullptr);
  mpc::gui::refresh_run(state);
  mpc::gui::finish_pending_run(state);
  REQUIRE(state.run != nullptr);
  CHECK(state.run->scenario.model == "quadrotor");
  mpc::gui::remove_log_sink();
}

TEST_CASE("the robot view is chosen by model name, else by state names", "[gui][robot]") {
  using mpc::gui::RobotViewKind;
  using mpc::gui::select_robot_view;
  const mpc::ModelRegistry& reg = mpc::builtin_models();
  const std::map<std::string, RobotViewKind> expected = {{"tumbller", RobotViewKind::cart_pole},
                                                         {"ballbot", RobotViewKind::ballbot},
                                                         {"ballbot3d", RobotViewKind::ballbot3d},
                                                         {"quadrotor", RobotViewKind::aerial},
                                                         {"diffdrive", RobotViewKind::ground}};
  for (const std::string& name : reg.names()) {
    const mpc::RobotModel* m = reg.find(name);
    const RobotViewKind by_name = select_robot_view(name, m->state_names);
    const RobotViewKind by_states = select_robot_view("renamed", m->state_names);
    INFO(name);
    CHECK(by_name == by_states);  // the state names alone pick the same drawing
    const auto it = expected.find(name);
    if (it != expected.end()) CHECK(by_name == it->second);
  }
  CHECK(select_robot_view("x", {"x", "y"}) == RobotViewKind::path2d);
  CHECK(select_robot_view("x", {"a", "b", "c"}) == RobotViewKind::state_bars);
  CHECK(select_robot_view("tumbller", {"a", "b"}) == RobotViewKind::state_bars);  // name but not its states
  CHECK(std::string(mpc::gui::to_string(RobotViewKind::aerial)).find("top") != std::string::npos);
}

TEST_CASE("world-to-screen fit keeps the run and reference paths inside the view, equal aspect", "[gui][robot]") {
  const mpc::Session session = mpc::load_session(mpc::test::source_path("sessions/drone_step.yaml"));
  mpc::Simulator sim(mpc::build_scenario(session));
  const mpc::Trace& tr = sim.run();
  const int ix = mpc::gui::index_of(tr.state_names, "x"), iy = mpc::gui::index_of(tr.state_names, "y"),
            iz = mpc::gui::index_of(tr.state_names, "z");
  REQUIRE(ix >= 0);
  REQUIRE(iz >= 0);
  const float margin = 18.0f;
  for (const auto& [a, b] : {std::pair{ix, iy}, std::pair{ix, iz}}) {
    mpc::gui::WorldBox box;
    for (int k = 0; k < tr.steps(); ++k) {
      box.add(tr.x(a, k), tr.x(b, k));
      box.add(tr.x_ref(a, k), tr.x_ref(b, k));
    }
    for (const ImVec2 p0 : {ImVec2(1200, 500), ImVec2(0, 0)})
      for (const ImVec2 size : {ImVec2(390, 140), ImVec2(190, 300), ImVec2(60, 60)}) {
        const ImVec2 p1(p0.x + size.x, p0.y + size.y);
        const mpc::gui::WorldToScreen v = mpc::gui::fit_world(box, p0, p1, margin, 0.4);
        for (int k = 0; k < tr.steps(); ++k)
          for (const auto& m : {&tr.x, &tr.x_ref}) {
            const ImVec2 s = v.at((*m)(a, k), (*m)(b, k));
            CHECK(s.x >= p0.x + margin - 0.5f);
            CHECK(s.x <= p1.x - margin + 0.5f);
            CHECK(s.y >= p0.y + margin - 0.5f);
            CHECK(s.y <= p1.y - margin + 0.5f);
          }
        // Equal aspect, y up, and the inverse map.
        const ImVec2 o = v.at(0.0, 0.0), ex = v.at(1.0, 0.0), ey = v.at(0.0, 1.0);
        CHECK(ex.x - o.x == Approx(o.y - ey.y));
        CHECK(v.world_x(ex.x) == Approx(1.0));
        CHECK(v.world_y(ey.y) == Approx(1.0).margin(1e-6));
      }
  }
  // A degenerate box (the drone never leaves y = 0) still gives a finite scale.
  mpc::gui::WorldBox flat;
  flat.add(0.0, 0.0);
  flat.add(1.0, 0.0);
  const auto v = mpc::gui::fit_world(flat, ImVec2(0, 0), ImVec2(400, 200), 10.0f, 0.4);
  CHECK(std::isfinite(v.scale));
  CHECK(v.scale == Approx(380.0));  // x span 1 m across 380 px
  CHECK(v.at(0.5, 0.0).y == Approx(100.0f));
  const auto split = mpc::gui::split_canvas(ImVec2(0, 0), ImVec2(400, 300), 6.0f);
  CHECK(split.a1.y < split.b0.y);  // stacked when not wide
  const auto wide = mpc::gui::split_canvas(ImVec2(0, 0), ImVec2(800, 300), 6.0f);
  CHECK(wide.a1.x < wide.b0.x);
}

TEST_CASE("ballbot pose: the ball rolls by r (theta + phi) and the body leans by phi", "[gui][robot]") {
  const double r = 0.0762, L = 1.0;
  const auto rest = mpc::gui::ballbot_pose(0.0, 0.0, r, L);
  CHECK(rest.ball_x == 0.0);
  CHECK(rest.ball_y == Approx(r));
  CHECK(rest.top_x == Approx(0.0));
  CHECK(rest.top_y == Approx(r + L));
  const auto moved = mpc::gui::ballbot_pose(2.0 / r, 0.0, r, L);  // the 2 m step's final state
  CHECK(moved.ball_x == Approx(2.0));
  CHECK(moved.top_x == Approx(2.0));
  const auto lean = mpc::gui::ballbot_pose(1.0, 0.1, r, L);
  CHECK(lean.ball_x == Approx(r * 1.1));
  CHECK(lean.rotation == Approx(1.1));
  CHECK(lean.top_x - lean.ball_x == Approx(L * std::sin(0.1)));
  CHECK(lean.top_y - lean.ball_y == Approx(L * std::cos(0.1)));
  CHECK(std::hypot(lean.top_x - lean.ball_x, lean.top_y - lean.ball_y) == Approx(L));
}

TEST_CASE("reference kinds come from the engine and switching kind gives a valid reference", "[gui][reference]") {
  const mpc::RobotModel& tumbller = mpc::builtin_models().get("tumbller");
  const auto sine = mpc::gui::reference_kind_ui("sine");
  CHECK(sine.known);
  CHECK(sine.uses_state);
  CHECK_FALSE(sine.uses_states);
  std::set<std::string> params;
  for (const auto& p : sine.params) params.insert(p.name);
  CHECK(params.count("amplitude") == 1);
  CHECK(params.count("omega") == 1);
  CHECK(params.count("phase") == 1);
  const std::vector<std::string> req = sine.required();
  const std::set<std::string> required(req.begin(), req.end());
  CHECK(required.count("amplitude") == 1);
  CHECK(required.count("omega") == 1);
  CHECK(required.count("phase") == 0);
  CHECK_FALSE(mpc::gui::reference_kind_ui("no_such_kind").known);
  CHECK(mpc::gui::reference_kind_ui("csv").uses_file);

  // From every model's default session to every kind: the switch keeps what fits and, except
  // for a file-based kind without its file or a path kind the model has no states for,
  // make_reference accepts it.
  for (const auto& [model, path] : shipped_default_sessions()) {
    const mpc::Session s = mpc::load_session(path);
    const mpc::RobotModel& m = mpc::builtin_models().get(model);
    for (const std::string& kind : mpc::reference_kinds()) {
      INFO(model << " -> " << kind);
      const mpc::ReferenceConfig c =
          mpc::gui::switch_reference_kind(s.reference, kind, m.state_names, m.nu(), s.source_dir);
      CHECK(c.kind == kind);
      const auto info = mpc::gui::reference_kind_ui(kind);
      std::string error;
      if (!info.uses_file && !info.uses_states)
        CHECK(mpc::gui::reference_accepted(c, m.state_names, m.nu(), s.source_dir, &error));
      for (const std::string& r : info.required()) CHECK(c.params.count(r) == 1);
    }
  }
  // A path kind on the quadrotor picks its position states.
  const mpc::RobotModel& quad = mpc::builtin_models().get("quadrotor");
  const mpc::Session drone = mpc::load_session(mpc::test::source_path("sessions/drone_step.yaml"));
  for (const char* kind : {"circle", "spiral"}) {
    if (!mpc::gui::reference_kind_ui(kind).known) continue;
    const mpc::ReferenceConfig c = mpc::gui::switch_reference_kind(drone.reference, kind, quad.state_names, quad.nu());
    INFO(kind);
    CHECK(mpc::gui::reference_accepted(c, quad.state_names, quad.nu(), ""));
    REQUIRE(c.states.size() >= 2);
    CHECK(c.states[0] == "x");
    CHECK(c.states[1] == "y");
  }
  // Sine -> step keeps the driven state.
  const mpc::Session s = default_session();
  const mpc::ReferenceConfig step = mpc::gui::switch_reference_kind(s.reference, "step", tumbller.state_names, 1);
  CHECK(step.state == s.reference.state);
  CHECK(mpc::gui::reference_accepted(step, tumbller.state_names, 1, ""));
}

TEST_CASE("the studio runs every model's default session: tuning panel, plots and robot view", "[gui][robot]") {
  const auto sessions = shipped_default_sessions();
  REQUIRE(sessions.size() >= 3);
  for (const auto& [model, path] : sessions) {
    INFO(model << ": " << path);
    const mpc::Session session = mpc::load_session(path);
    const std::string png_path = temp_png(("mpcstudio_test_" + model + ".png").c_str());
    mpc::gui::RenderOptions opt;
    opt.width = 1400;
    opt.height = 900;
    opt.frames = 2;
    mpc::gui::render_session_png(session, png_path, opt);
    const Png png = load_png(png_path);
    CHECK(png.width == 1400);
    CHECK(png.height == 900);
    CHECK(distinct_colors(png) > 200);
    // The robot panel: below the metrics, right column (menu bar height ≈ one text line).
    const mpc::gui::StudioLayout l = mpc::gui::studio_layout(ImVec2(1400, 900), 20.0f, mpc::gui::ViewFlags{});
    const int x0 = static_cast<int>(l.robot.pos.x) + 10, x1 = static_cast<int>(l.robot.pos.x + l.robot.size.x) - 10;
    const int y0 = static_cast<int>(l.robot.pos.y) + 40, y1 = static_cast<int>(l.robot.pos.y + l.robot.size.y) - 10;
    CHECK(drawn_pixels(png, x0, y0, x1, y1) > 1500);
  }
}
