// GUI: min/max decimation, offscreen (OSMesa) renders of the studio and of the plots, and
// the studio frame re-simulating when the edited session changes.
#include <imgui.h>
#include <stb_image.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <set>

#include "app.hpp"
#include "backend.hpp"
#include "gui_state.hpp"
#include "mpc/error.hpp"
#include "mpc/scenario.hpp"
#include "mpc/session.hpp"
#include "mpc/store.hpp"
#include "offscreen.hpp"
#include "panels.hpp"
#include "plot.hpp"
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
  const int r = static_cast<int>((color >> IM_COL32_R_SHIFT) & 0xFF), g = static_cast<int>((color >> IM_COL32_G_SHIFT) & 0xFF),
            b = static_cast<int>((color >> IM_COL32_B_SHIFT) & 0xFF);
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < png.rgba.size(); i += 4)
    if (std::abs(png.rgba[i] - r) <= tol && std::abs(png.rgba[i + 1] - g) <= tol && std::abs(png.rgba[i + 2] - b) <= tol)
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
  y[12345] = 5.0;   // spikes a plain subsampling would miss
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
