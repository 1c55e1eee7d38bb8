// The Solver section's data: rows from the engine's settings table, slider ranges, edits.
#include "solver_panel_model.hpp"

#include <algorithm>
#include <cmath>

namespace mpc::gui {

namespace {

const char* const kSettingPrefix = "controller.solver.settings.";

/// ⌊log10 v⌋ and ⌈log10 v⌉ of v > 0, counting values within 1e-6 decades of a power of ten
/// as that power (log10 of 1e-4, or of its float rounding, lands just off -4).
double decade_floor(double v) { return std::floor(std::log10(v) + 1e-6); }
double decade_ceil(double v) { return std::ceil(std::log10(v) - 1e-6); }

}  // namespace

RealRange real_setting_range(double default_value, double anchor) {
  RealRange r;
  const double values[] = {default_value, anchor};
  double largest = 0.0;
  bool negative = false;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    largest = std::max(largest, std::abs(v));
    negative = negative || v < 0.0;
  }
  if (negative) {
    r.logarithmic = false;
    r.hi = std::pow(10.0, decade_ceil(largest) + 1.0);
    r.lo = -r.hi;
    return r;
  }
  double smallest_positive = 0.0, largest_positive = 0.0;
  for (double v : values) {
    if (!std::isfinite(v) || v <= 0.0) continue;
    smallest_positive = smallest_positive > 0.0 ? std::min(smallest_positive, v) : v;
    largest_positive = std::max(largest_positive, v);
  }
  if (largest_positive <= 0.0) return r;  // both zero: [1e-3, 1e3]
  r.lo = std::pow(10.0, decade_floor(smallest_positive) - 2.0);
  r.hi = std::pow(10.0, decade_ceil(largest_positive) + 2.0);
  return r;
}

double round_significant(double v, int digits) {
  if (v == 0.0 || !std::isfinite(v) || digits < 1) return v;
  const double scale = std::pow(10.0, static_cast<double>(digits) - 1.0 - decade_floor(std::abs(v)));
  const double r = std::round(v * scale) / scale;
  return std::isfinite(r) ? r : v;
}

bool SolverPanelModel::valid() const {
  return other_problems.empty() &&
         std::all_of(rows.begin(), rows.end(), [](const SettingRow& r) { return r.problems.empty(); });
}

bool SolverPanelModel::all_default() const {
  return std::all_of(rows.begin(), rows.end(), [](const SettingRow& r) { return r.is_default(); });
}

std::string setting_named_by(const std::string& message) {
  const std::string prefix = kSettingPrefix;
  if (message.compare(0, prefix.size(), prefix) != 0) return "";
  const std::size_t end = message.find(": ", prefix.size());
  return end == std::string::npos ? std::string() : message.substr(prefix.size(), end - prefix.size());
}

SolverPanelModel solver_panel_model(const SolverConfig& config) {
  SolverPanelModel m;
  SolverConfig defaults;
  defaults.name = config.name;
  const std::vector<SettingInfo> current = solver_settings(config);
  const std::vector<SettingInfo> initial = solver_settings(defaults);
  m.rows.reserve(current.size());
  for (std::size_t i = 0; i < current.size(); ++i) {
    SettingRow row;
    row.setting = current[i];
    row.default_value = i < initial.size() ? initial[i].value : current[i].value;
    m.rows.push_back(std::move(row));
  }
  for (const std::string& message : config.validate()) {
    const std::string name = setting_named_by(message);
    const auto it =
        std::find_if(m.rows.begin(), m.rows.end(), [&](const SettingRow& r) { return r.setting.name == name; });
    if (it != m.rows.end())
      it->problems.push_back(message);
    else
      m.other_problems.push_back(message);
  }
  return m;
}

double sanitize_setting_value(SettingType type, double value) {
  switch (type) {
    case SettingType::integer:
      if (!std::isfinite(value)) return value < 0.0 ? 0.0 : 2e9;
      return std::clamp(std::round(value), 0.0, 2e9);
    case SettingType::boolean:
      return value != 0.0 ? 1.0 : 0.0;
    case SettingType::real:
      break;
  }
  return value;
}

bool apply_solver_setting(SolverConfig& config, const std::string& name, double value) {
  const std::vector<SettingInfo> settings = solver_settings(config);
  const auto it = std::find_if(settings.begin(), settings.end(), [&](const SettingInfo& s) { return s.name == name; });
  if (it == settings.end()) {
    set_solver_setting(config, name, value);  // throws InputError naming the setting and the known ones
    return false;
  }
  if (it->type == SettingType::real && !std::isfinite(value)) return false;
  const double v = sanitize_setting_value(it->type, value);
  if (v == it->value) return false;
  set_solver_setting(config, name, v);
  return true;
}

bool reset_solver_settings(SolverConfig& config) {
  SolverConfig defaults;
  defaults.name = config.name;
  bool changed = false;
  for (const SettingInfo& s : solver_settings(defaults))
    changed = apply_solver_setting(config, s.name, s.value) || changed;
  return changed;
}

}  // namespace mpc::gui
