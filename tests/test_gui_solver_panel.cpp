// GUI Solver section: its rows follow the engine's settings table of the selected solver, every
// real setting gets a slider range holding its default and its value, an edit changes exactly
// the setting it names, validate() messages land on the row they name, and in the studio a
// solver-setting edit re-runs the closed loop while a rejected one keeps the last good run.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>

#include "app.hpp"
#include "backend.hpp"
#include "gui_state.hpp"
#include "mpc/common/error.hpp"
#include "mpc/session/session.hpp"
#include "solver_panel_model.hpp"
#include "test_helpers.hpp"

namespace {

using mpc::SettingInfo;
using mpc::SettingType;
using mpc::SolverConfig;

SolverConfig config_of(const std::string& name) {
  SolverConfig c;
  c.name = name;
  return c;
}

/// The settings of solver `name` as `c` holds them (whatever c selects).
std::vector<SettingInfo> settings_of(const SolverConfig& c, const std::string& name) {
  SolverConfig d = c;
  d.name = name;
  return mpc::solver_settings(d);
}

bool same_values(const std::vector<SettingInfo>& a, const std::vector<SettingInfo>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].name != b[i].name || a[i].value != b[i].value) return false;
  return true;
}

/// A valid-typed value different from `s.value`.
double other_value(const SettingInfo& s) {
  switch (s.type) {
    case SettingType::real:
      return s.value > 0.0 ? s.value * 3.0 : 0.25;
    case SettingType::integer:
      return s.value + 2.0;
    case SettingType::boolean:
      return s.value != 0.0 ? 0.0 : 1.0;
  }
  return 0.0;
}

bool contains(const mpc::gui::RealRange& r, double v) { return r.lo <= v && v <= r.hi; }

}  // namespace

TEST_CASE("solver panel rows are the selected solver's settings table", "[gui-solver]") {
  for (const std::string& name : mpc::solver_names()) {
    INFO(name);
    const SolverConfig c = config_of(name);
    const mpc::gui::SolverPanelModel m = mpc::gui::solver_panel_model(c);
    const std::vector<SettingInfo> table = mpc::solver_settings(c);
    REQUIRE(!table.empty());
    REQUIRE(m.rows.size() == table.size());
    for (std::size_t i = 0; i < table.size(); ++i) {
      CHECK(m.rows[i].setting.name == table[i].name);
      CHECK(m.rows[i].setting.type == table[i].type);
      CHECK(m.rows[i].default_value == table[i].value);
      CHECK(m.rows[i].is_default());
      CHECK(m.rows[i].problems.empty());
      // Every setting says what it does (the row's tooltip), distinct from the others.
      CHECK(!table[i].description.empty());
      for (std::size_t j = 0; j < i; ++j) CHECK(table[j].description != table[i].description);
    }
    CHECK(m.valid());
    CHECK(m.all_default());
  }
  // The rows change with the selection: riccati has eps_gap, ADMM has rho, neither has the other's.
  const auto has = [](const mpc::gui::SolverPanelModel& m, const std::string& n) {
    return std::any_of(m.rows.begin(), m.rows.end(),
                       [&](const mpc::gui::SettingRow& r) { return r.setting.name == n; });
  };
  CHECK(has(mpc::gui::solver_panel_model(config_of("riccati")), "eps_gap"));
  CHECK_FALSE(has(mpc::gui::solver_panel_model(config_of("riccati")), "rho"));
  CHECK(has(mpc::gui::solver_panel_model(config_of("admm")), "rho"));
  CHECK_FALSE(has(mpc::gui::solver_panel_model(config_of("admm")), "eps_gap"));
}

TEST_CASE("every real setting's slider range holds its default and its value", "[gui-solver]") {
  int reals = 0;
  for (const std::string& name : mpc::solver_names()) {
    for (const SettingInfo& s : mpc::solver_settings(config_of(name))) {
      if (s.type != SettingType::real) continue;
      ++reals;
      INFO(name << "." << s.name << " default " << s.value);
      const mpc::gui::RealRange r = mpc::gui::real_setting_range(s.value, s.value);
      CHECK(r.logarithmic);
      CHECK(r.lo > 0.0);
      CHECK(r.lo < r.hi);
      if (s.value > 0.0) {
        CHECK(contains(r, s.value));
        CHECK(r.hi / r.lo >= 1e4 * 0.999);  // at least two decades on each side
      }
      // Values far from the default (as typed with Ctrl+click) widen the range to hold both.
      for (double anchor : {1e-12, 1e-9, 1e-3, 0.995, 1.0, 1.95, 4000.0, 1e6}) {
        const mpc::gui::RealRange w = mpc::gui::real_setting_range(s.value, anchor);
        INFO("anchor " << anchor);
        CHECK(contains(w, anchor));
        if (s.value > 0.0) CHECK(contains(w, s.value));
        CHECK(w.lo > 0.0);
      }
    }
  }
  CHECK(reals >= 10);
  // The values the solvers ship with, well inside (not at an end where the slider cannot move on).
  const mpc::gui::RealRange eps = mpc::gui::real_setting_range(1e-9, 1e-9);
  CHECK(eps.lo <= 1e-11);
  CHECK(eps.hi >= 1e-7);
  const mpc::gui::RealRange tau = mpc::gui::real_setting_range(0.995, 0.995);
  CHECK(tau.lo <= 1e-2);
  CHECK(tau.hi >= 10.0);
  // A zero (time_limit: none) leaves the positive range to the other value; both zero: a default range.
  const mpc::gui::RealRange zero = mpc::gui::real_setting_range(0.0, 0.0);
  CHECK(zero.lo > 0.0);
  CHECK(zero.hi > zero.lo);
  CHECK(contains(mpc::gui::real_setting_range(0.0, 0.05), 0.05));
  // A negative value (typed) gets a linear range over both signs.
  const mpc::gui::RealRange neg = mpc::gui::real_setting_range(0.1, -2.0);
  CHECK_FALSE(neg.logarithmic);
  CHECK(contains(neg, -2.0));
  CHECK(contains(neg, 0.1));
  // Float round-off of the anchor (kept in ImGui's float storage during a drag) gives the same range.
  for (double v : {1e-4, 1e-9, 0.995, 2.0, 30.0}) {
    const mpc::gui::RealRange a = mpc::gui::real_setting_range(v, v);
    const mpc::gui::RealRange b = mpc::gui::real_setting_range(v, static_cast<double>(static_cast<float>(v)));
    CHECK(a.lo == b.lo);
    CHECK(a.hi == b.hi);
  }
}

TEST_CASE("applying a value changes exactly that setting of the selected solver", "[gui-solver]") {
  const std::vector<std::string> names = mpc::solver_names();
  for (const std::string& name : names) {
    const std::vector<SettingInfo> defaults = mpc::solver_settings(config_of(name));
    for (std::size_t i = 0; i < defaults.size(); ++i) {
      INFO(name << "." << defaults[i].name);
      SolverConfig c = config_of(name);
      std::vector<std::vector<SettingInfo>> others;
      for (const std::string& n : names) others.push_back(settings_of(c, n));
      const double v = other_value(defaults[i]);
      REQUIRE(mpc::gui::apply_solver_setting(c, defaults[i].name, v));
      CHECK(c.name == name);
      const std::vector<SettingInfo> after = mpc::solver_settings(c);
      REQUIRE(after.size() == defaults.size());
      for (std::size_t j = 0; j < after.size(); ++j) {
        INFO("row " << after[j].name);
        CHECK(after[j].value == (j == i ? v : defaults[j].value));
      }
      for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] != name) CHECK(same_values(settings_of(c, names[k]), others[k]));
      // The same value again is no change; the panel row shows the edit.
      CHECK_FALSE(mpc::gui::apply_solver_setting(c, defaults[i].name, v));
      const mpc::gui::SolverPanelModel m = mpc::gui::solver_panel_model(c);
      CHECK_FALSE(m.rows[i].is_default());
      CHECK(m.rows[i].default_value == defaults[i].value);
      CHECK_FALSE(m.all_default());
      // "Defaults" restores the selected solver only.
      SolverConfig other_edited = c;
      const std::string other_name = name == "admm" ? "ipm" : "admm";
      other_edited.name = other_name;
      const SettingInfo first_other = mpc::solver_settings(other_edited).front();
      REQUIRE(mpc::gui::apply_solver_setting(other_edited, first_other.name, other_value(first_other)));
      other_edited.name = name;
      const std::vector<SettingInfo> edited_other = settings_of(other_edited, other_name);
      CHECK(mpc::gui::reset_solver_settings(other_edited));
      CHECK(same_values(mpc::solver_settings(other_edited), defaults));
      CHECK(same_values(settings_of(other_edited, other_name), edited_other));
      CHECK_FALSE(mpc::gui::reset_solver_settings(other_edited));
    }
  }
}

TEST_CASE("solver panel edits are sanitized by type; unknown settings are refused", "[gui-solver]") {
  using mpc::gui::sanitize_setting_value;
  CHECK(sanitize_setting_value(SettingType::integer, -5.0) == 0.0);
  CHECK(sanitize_setting_value(SettingType::integer, 2.6) == 3.0);
  CHECK(sanitize_setting_value(SettingType::integer, 1e12) == 2e9);
  CHECK(sanitize_setting_value(SettingType::boolean, 0.3) == 1.0);
  CHECK(sanitize_setting_value(SettingType::boolean, 0.0) == 0.0);
  CHECK(sanitize_setting_value(SettingType::real, -1.5) == -1.5);
  CHECK(sanitize_setting_value(SettingType::real, 1e-9) == 1e-9);
  // What a slider drag stores: four significant digits, as the field then shows it.
  CHECK(mpc::gui::round_significant(0.00123417, 4) == 0.001234);
  CHECK(mpc::gui::round_significant(1.00004e-9, 4) == 1e-9);
  CHECK(mpc::gui::round_significant(0.995, 4) == 0.995);
  CHECK(mpc::gui::round_significant(-2.34567, 4) == -2.346);
  CHECK(mpc::gui::round_significant(4000.4, 4) == 4000.0);
  CHECK(mpc::gui::round_significant(0.0, 4) == 0.0);

  SolverConfig c = config_of("ipm");
  CHECK(mpc::gui::apply_solver_setting(c, "max_iter", 12.4));
  CHECK(c.ipm.max_iter == 12);
  CHECK(mpc::gui::apply_solver_setting(c, "max_iter", -3.0));
  CHECK(c.ipm.max_iter == 0);  // clamped at 0; validate() then asks for at least 1
  CHECK(mpc::gui::apply_solver_setting(c, "warm_start", 1.0));
  CHECK(c.ipm.warm_start);
  CHECK(mpc::gui::apply_solver_setting(c, "step_fraction", 0.9));
  CHECK(c.ipm.step_fraction == 0.9);
  CHECK_FALSE(mpc::gui::apply_solver_setting(c, "step_fraction", std::numeric_limits<double>::quiet_NaN()));
  CHECK(c.ipm.step_fraction == 0.9);
  CHECK(mpc::gui::apply_solver_setting(c, "time_limit", 0.05));  // a zero default stays editable
  CHECK(c.ipm.time_limit == 0.05);
  CHECK(mpc::gui::apply_solver_setting(c, "time_limit", 0.0));
  CHECK(c.ipm.time_limit == 0.0);
  CHECK_THROWS_AS(mpc::gui::apply_solver_setting(c, "rho", 1.0), mpc::InputError);  // an ADMM setting
  SolverConfig unknown = config_of("nope");
  CHECK_THROWS_AS(mpc::gui::apply_solver_setting(unknown, "rho", 1.0), mpc::InputError);
}

TEST_CASE("validate() messages land on the row of the setting they name", "[gui-solver]") {
  CHECK(mpc::gui::setting_named_by("controller.solver.settings.rho: must be > 0, got -1") == "rho");
  CHECK(mpc::gui::setting_named_by("controller.solver.name: unknown solver 'x'").empty());
  CHECK(mpc::gui::setting_named_by("controller.solver.settings.rho").empty());

  SolverConfig c = config_of("riccati");
  REQUIRE(mpc::gui::apply_solver_setting(c, "step_fraction", 1.5));
  mpc::gui::SolverPanelModel m = mpc::gui::solver_panel_model(c);
  CHECK_FALSE(m.valid());
  CHECK(m.other_problems.empty());
  for (const mpc::gui::SettingRow& r : m.rows) {
    INFO(r.setting.name);
    if (r.setting.name == "step_fraction") {
      REQUIRE(r.problems.size() == 1);
      CHECK(r.problems[0].find("controller.solver.settings.step_fraction") == 0);
      CHECK(r.problems[0] == c.validate().front());  // the engine's own message
    } else {
      CHECK(r.problems.empty());
    }
  }
  REQUIRE(mpc::gui::apply_solver_setting(c, "step_fraction", 0.99));
  CHECK(mpc::gui::solver_panel_model(c).valid());

  // Every solver: a negative value of any real setting or a zero of any integer one, if
  // rejected, shows every message of validate() exactly once, on the row it names.
  for (const std::string& name : mpc::solver_names()) {
    for (const SettingInfo& s : mpc::solver_settings(config_of(name))) {
      if (s.type == SettingType::boolean) continue;
      INFO(name << "." << s.name);
      SolverConfig bad = config_of(name);
      mpc::gui::apply_solver_setting(bad, s.name, s.type == SettingType::real ? -1.0 : 0.0);
      const std::vector<std::string> messages = bad.validate();
      const mpc::gui::SolverPanelModel bm = mpc::gui::solver_panel_model(bad);
      std::size_t shown = bm.other_problems.size();
      for (const mpc::gui::SettingRow& r : bm.rows) {
        shown += r.problems.size();
        for (const std::string& p : r.problems) CHECK(mpc::gui::setting_named_by(p) == r.setting.name);
      }
      CHECK(shown == messages.size());
      CHECK(bm.valid() == messages.empty());
    }
  }

  // An unknown name: no rows, the engine's message about the name.
  const mpc::gui::SolverPanelModel unknown = mpc::gui::solver_panel_model(config_of("nope"));
  CHECK(unknown.rows.empty());
  REQUIRE(unknown.other_problems.size() == 1);
  CHECK(unknown.other_problems[0].find("controller.solver.name") == 0);
}

TEST_CASE("studio re-runs on a riccati setting edit and keeps the last good run on a rejected one", "[gui-solver]") {
  mpc::Session session = mpc::load_session(mpc::test::source_path("sessions/tumbller_sine.yaml"));
  session.controller.solver.name = "riccati";
  mpc::gui::GuiState state;
  mpc::gui::init_gui_state(state, session);
  std::unique_ptr<mpc::gui::Backend> backend = mpc::gui::make_osmesa_backend();
  // Tall enough that the Solver section is on screen below weights, timing and bounds.
  backend->init({1400, 1900, "test"});
  mpc::gui::Image last;
  const auto frame = [&] {
    backend->new_frame();
    mpc::gui::draw_studio(state);
    backend->render();
    last = backend->read_pixels();
    backend->present();
  };

  frame();
  REQUIRE(state.run != nullptr);
  CHECK(state.revision == 1);
  CHECK(state.run_error.empty());
  frame();
  CHECK(state.revision == 1);

  SolverConfig& sc = state.session.controller.solver;
  REQUIRE(mpc::gui::apply_solver_setting(sc, "eps_gap", 1e-6));  // what the row's slider does
  frame();
  CHECK(state.revision == 2);
  CHECK(state.run->scenario.solver.riccati.eps_gap == 1e-6);
  mpc::gui::write_png(last, (std::filesystem::temp_directory_path() / "mpcstudio_solver_panel_riccati.png").string());

  // An ADMM setting has no effect on a riccati run: no re-simulation.
  sc.admm.rho = 7.0;
  frame();
  CHECK(state.revision == 2);

  // A value riccati's validate() rejects: the engine's message, the last good run stays.
  const auto good = state.run;
  REQUIRE(mpc::gui::apply_solver_setting(sc, "step_fraction", 1.5));
  frame();
  frame();
  CHECK(state.revision == 2);
  CHECK(state.run == good);
  CHECK(state.run_error.find("controller.solver.settings.step_fraction") != std::string::npos);
  const std::string invalid_png =
      (std::filesystem::temp_directory_path() / "mpcstudio_solver_panel_invalid.png").string();
  mpc::gui::write_png(last, invalid_png);
  CHECK(std::filesystem::file_size(invalid_png) > 1000);

  // "Defaults": valid again, re-simulated with the shipped riccati settings.
  REQUIRE(mpc::gui::reset_solver_settings(sc));
  frame();
  CHECK(state.revision == 3);
  CHECK(state.run_error.empty());
  CHECK(state.run->scenario.solver.riccati.step_fraction == mpc::RiccatiSettings{}.step_fraction);
  backend->shutdown();
}
