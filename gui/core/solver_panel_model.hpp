#pragma once
// What the Solver section of the tuning panel shows and edits, without ImGui: the selected
// solver's settings from the engine's table (mpc::solver_settings) with their defaults and the
// validate() messages that name them, the slider range of a real setting, and the edits (one
// setting; all of the selected solver's settings back to their defaults).
#include <string>
#include <vector>

#include "mpc/solvers/solver_factory.hpp"

namespace mpc::gui {

/// Slider range of a real setting.
struct RealRange {
  double lo = 1e-3, hi = 1e3;
  bool logarithmic = true;  ///< log-spaced over [lo, hi] (0 < lo); false: linear (a negative value)
};

/// Slider range of a real setting whose default is `default_value`, with the slider's value
/// `anchor` (the value when the drag started, so the range holds still during a drag).
/// Over the positive ones among {default_value, anchor}, with v₋ their minimum and v₊ their
/// maximum: [10^(⌊log10 v₋⌋ − 2), 10^(⌈log10 v₊⌉ + 2)], log-spaced (four or more decades
/// around both values). Zeros are left out (the panel edits "exactly 0" with a checkbox);
/// none positive: [1e-3, 1e3]. A negative one: linear over [−m, m], m = 10^(⌈log10 max|v|⌉ + 1).
RealRange real_setting_range(double default_value, double anchor);

/// `v` rounded to `digits` significant digits (a slider's value, so that what it stores reads
/// as it is shown: 0.001234, not 0.00123417...); 0 and non-finite values unchanged.
double round_significant(double v, int digits);

/// One row of the section.
struct SettingRow {
  SettingInfo setting;                ///< name, type and current value
  double default_value = 0.0;         ///< the value a default SolverConfig of this solver has
  std::vector<std::string> problems;  ///< SolverConfig::validate() messages naming this setting
  bool is_default() const { return setting.value == default_value; }
};

/// The section of the selected solver (`config.name`).
struct SolverPanelModel {
  std::vector<SettingRow> rows;             ///< in solver_settings() order; empty for an unknown name
  std::vector<std::string> other_problems;  ///< validate() messages naming no row (an unknown name)
  bool valid() const;                       ///< no message at all
  bool all_default() const;                 ///< every row at its default
};

SolverPanelModel solver_panel_model(const SolverConfig& config);

/// The setting a validate() message names: "controller.solver.settings.rho: must be > 0, got -1"
/// → "rho"; "" when it names none.
std::string setting_named_by(const std::string& message);

/// The value an edit stores: integers rounded to the nearest and clamped to [0, 2e9], booleans
/// 0 or 1 (any non-zero is true), reals unchanged.
double sanitize_setting_value(SettingType type, double value);

/// Sets setting `name` of the selected solver to sanitize_setting_value(value). Returns true
/// if the value changed; a non-finite real changes nothing. Throws InputError (from
/// set_solver_setting) for a setting the solver does not have.
bool apply_solver_setting(SolverConfig& config, const std::string& name, double value);

/// Sets every setting of the selected solver back to its default; the other solvers'
/// settings and the name stay. Returns true if anything changed.
bool reset_solver_settings(SolverConfig& config);

}  // namespace mpc::gui
