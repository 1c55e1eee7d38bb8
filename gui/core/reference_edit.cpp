// Reference kinds as the engine describes them, and switching a session's reference kind.
#include "reference_edit.hpp"

#include <algorithm>

#include "mpc/common/error.hpp"

namespace mpc::gui {

namespace {

/// Candidate choices of driven states, most plausible first: x, y, z (in the model's order of
/// those names), else the first states.
std::vector<std::vector<std::string>> state_choices(const std::vector<std::string>& names) {
  std::vector<std::string> pos;
  for (const char* n : {"x", "y", "z"})
    if (std::find(names.begin(), names.end(), n) != names.end()) pos.emplace_back(n);
  std::vector<std::string> planar;  // ballbot3d-like: theta_x, theta_y
  for (const char* n : {"theta_x", "theta_y"})
    if (std::find(names.begin(), names.end(), n) != names.end()) planar.emplace_back(n);
  std::vector<std::vector<std::string>> out;
  for (std::size_t k = 2; k <= pos.size(); ++k) out.emplace_back(pos.begin(), pos.begin() + static_cast<long>(k));
  if (planar.size() == 2) out.push_back(planar);
  for (std::size_t k = 1; k <= std::min<std::size_t>(names.size(), 3); ++k)
    out.emplace_back(names.begin(), names.begin() + static_cast<long>(k));
  return out;
}

/// Adds required parameters (1.0, or `values`' entry) until make_reference stops asking for one.
/// Returns true when the config is accepted.
bool fill_required(ReferenceConfig& c, const std::vector<std::string>& names, int nu, const std::string& dir,
                   const std::vector<std::string>& params, const std::map<std::string, double>& values,
                   std::vector<std::string>* required, std::string* last_where) {
  for (int attempt = 0; attempt < 16; ++attempt) {
    try {
      make_reference(c, names, nu, dir);
      return true;
    } catch (const InputError& e) {
      if (last_where != nullptr) *last_where = e.where();
      const std::string prefix = "reference.";
      if (e.where().rfind(prefix, 0) != 0) return false;
      const std::string key = e.where().substr(prefix.size());
      const bool is_param = std::find(params.begin(), params.end(), key) != params.end();
      if (!is_param || c.params.count(key) != 0) return false;
      const auto v = values.find(key);
      c.params[key] = v != values.end() ? v->second : 1.0;
      if (required != nullptr && std::find(required->begin(), required->end(), key) == required->end())
        required->push_back(key);
    } catch (const std::exception&) {
      return false;
    }
  }
  return false;
}

}  // namespace

bool reference_accepted(const ReferenceConfig& config, const std::vector<std::string>& state_names, int nu,
                        const std::string& source_dir, std::string* error) {
  try {
    make_reference(config, state_names, nu, source_dir);
    if (error != nullptr) error->clear();
    return true;
  } catch (const std::exception& e) {
    if (error != nullptr) *error = e.what();
    return false;
  }
}

std::vector<std::string> ReferenceKindUi::required() const {
  std::vector<std::string> out;
  for (const ReferenceParamInfo& p : params)
    if (p.required) out.push_back(p.name);
  return out;
}

ReferenceKindUi reference_kind_ui(const std::string& kind) {
  ReferenceKindUi ui;
  ui.kind = kind;
  for (const ReferenceKindInfo& k : reference_kind_info()) {
    if (k.kind != kind) continue;
    ui.known = true;
    ui.drives = k.drives;
    ui.summary = k.summary;
    ui.params = k.params;
    ui.uses_state = k.drives == "state";
    ui.uses_states = k.drives.rfind("states", 0) == 0;
    ui.uses_file = k.drives == "file";
  }
  return ui;
}

ReferenceConfig switch_reference_kind(const ReferenceConfig& from, const std::string& kind,
                                      const std::vector<std::string>& state_names, int nu,
                                      const std::string& source_dir) {
  const ReferenceKindUi info = reference_kind_ui(kind);
  std::vector<std::string> param_names;
  for (const ReferenceParamInfo& p : info.params) param_names.push_back(p.name);
  ReferenceConfig base;
  base.kind = kind;
  base.base = from.base;
  base.file = from.file;
  for (const std::string& p : param_names) {
    const auto it = from.params.find(p);
    if (it != from.params.end()) base.params[p] = it->second;
  }
  if (!info.uses_file) base.file.clear();  // only a file kind may name one
  // Shapes to try: the previous driven state(s) first, then the plausible choices.
  std::vector<ReferenceConfig> shapes;
  const auto add = [&](const std::string& state, const std::vector<std::string>& states) {
    ReferenceConfig c = base;
    c.state = state;
    c.states = states;
    shapes.push_back(c);
  };
  if (!info.uses_state && !info.uses_states) add("", {});  // drives nothing (constant)
  if (info.uses_state || !info.uses_states) {
    if (!from.state.empty()) add(from.state, {});
    if (!from.states.empty()) add(from.states.front(), {});
  }
  if (info.uses_states || !info.uses_state) {
    if (!from.states.empty()) add("", from.states);
    for (const auto& choice : state_choices(state_names)) add("", choice);
  }
  add("", {});
  for (const std::string& s : state_names) add(s, {});
  for (ReferenceConfig c : shapes) {
    if (fill_required(c, state_names, nu, source_dir, param_names, from.params, nullptr, nullptr)) return c;
  }
  // Nothing accepted (a csv kind without its file): the first shape with its required parameters.
  ReferenceConfig c = shapes.front();
  for (const std::string& r : info.required())
    if (!c.params.count(r)) {
      const auto it = from.params.find(r);
      c.params[r] = it != from.params.end() ? it->second : 1.0;
    }
  return c;
}

}  // namespace mpc::gui
