#include "mpc/solver_factory.hpp"

#include <cmath>
#include <variant>

#include "mpc/error.hpp"

namespace mpc {
namespace {

template <class S>
struct Field {
  const char* name;
  std::variant<double S::*, int S::*, bool S::*> member;
};

// One table per solver: the settings a session file may set, in the order they are written.
const std::vector<Field<AdmmSettings>>& admm_fields() {
  using S = AdmmSettings;
  static const std::vector<Field<S>> f = {
      {"rho", &S::rho},
      {"sigma", &S::sigma},
      {"alpha", &S::alpha},
      {"eps_abs", &S::eps_abs},
      {"eps_rel", &S::eps_rel},
      {"eps_prim_inf", &S::eps_prim_inf},
      {"eps_dual_inf", &S::eps_dual_inf},
      {"max_iter", &S::max_iter},
      {"check_interval", &S::check_interval},
      {"time_limit", &S::time_limit},
      {"warm_start", &S::warm_start},
      {"adaptive_rho", &S::adaptive_rho},
      {"scaling_iterations", &S::scaling_iterations},
      {"adaptive_rho_interval", &S::adaptive_rho_interval},
      {"adaptive_rho_tolerance", &S::adaptive_rho_tolerance},
      {"polish", &S::polish},
      {"polish_delta", &S::polish_delta},
      {"polish_refine_iter", &S::polish_refine_iter},
      {"shift_warm_start", &S::shift_warm_start},
      {"drop_free_rows", &S::drop_free_rows},
      {"anderson_memory", &S::anderson_memory},
      {"early_polish", &S::early_polish},
      {"early_polish_factor", &S::early_polish_factor},
      {"early_polish_max", &S::early_polish_max},
  };
  return f;
}

const std::vector<Field<IpmSettings>>& ipm_fields() {
  using S = IpmSettings;
  static const std::vector<Field<S>> f = {
      {"eps_abs", &S::eps_abs},
      {"eps_rel", &S::eps_rel},
      {"max_iter", &S::max_iter},
      {"time_limit", &S::time_limit},
      {"step_fraction", &S::step_fraction},
      {"warm_start", &S::warm_start},
      {"scaling_iterations", &S::scaling_iterations},
      {"polish", &S::polish},
  };
  return f;
}

const std::vector<Field<RiccatiSettings>>& riccati_fields() {
  using S = RiccatiSettings;
  static const std::vector<Field<S>> f = {
      {"eps_abs", &S::eps_abs},
      {"eps_rel", &S::eps_rel},
      {"eps_gap", &S::eps_gap},
      {"max_iter", &S::max_iter},
      {"time_limit", &S::time_limit},
      {"step_fraction", &S::step_fraction},
      {"warm_start", &S::warm_start},
      {"polish", &S::polish},
  };
  return f;
}

const std::vector<Field<ActiveSetSettings>>& active_set_fields() {
  using S = ActiveSetSettings;
  static const std::vector<Field<S>> f = {
      {"max_iter", &S::max_iter},
      {"tolerance", &S::tolerance},
      {"time_limit", &S::time_limit},
      {"hot_start", &S::hot_start},
  };
  return f;
}

template <class S>
std::vector<SettingInfo> read_fields(const S& s, const std::vector<Field<S>>& fields) {
  std::vector<SettingInfo> out;
  for (const auto& f : fields) {
    SettingInfo info;
    info.name = f.name;
    if (auto* d = std::get_if<double S::*>(&f.member)) {
      info.type = SettingType::real;
      info.value = s.*(*d);
    } else if (auto* i = std::get_if<int S::*>(&f.member)) {
      info.type = SettingType::integer;
      info.value = s.*(*i);
    } else {
      info.type = SettingType::boolean;
      info.value = (s.*std::get<bool S::*>(f.member)) ? 1.0 : 0.0;
    }
    out.push_back(info);
  }
  return out;
}

template <class S>
void write_field(S& s, const std::vector<Field<S>>& fields, const std::string& solver, const std::string& name,
                 double value) {
  const std::string where = "controller.solver.settings." + name;
  for (const auto& f : fields) {
    if (name != f.name) continue;
    if (auto* d = std::get_if<double S::*>(&f.member)) {
      s.*(*d) = value;
    } else if (auto* i = std::get_if<int S::*>(&f.member)) {
      if (value != std::floor(value) || std::abs(value) > 2e9)
        throw InputError(where, "expected an integer, got " + std::to_string(value));
      s.*(*i) = static_cast<int>(value);
    } else {
      s.*std::get<bool S::*>(f.member) = value != 0.0;
    }
    return;
  }
  std::string known;
  for (const auto& f : fields) known += (known.empty() ? "" : ", ") + std::string(f.name);
  throw InputError(where, "not a setting of solver '" + solver + "'; expected one of " + known);
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// Settings structs name their fields "<solver>.<field>"; in a session they live under settings.
void prefixed(std::vector<std::string>& out, const std::vector<std::string>& problems) {
  for (const auto& m : problems) {
    const auto dot = m.find('.');
    const auto colon = m.find(": ");
    const std::string field = (dot != std::string::npos && dot < colon) ? m.substr(dot + 1) : m;
    out.push_back("controller.solver.settings." + field);
  }
}

}  // namespace

std::vector<std::string> solver_names() { return {"admm", "ipm", "riccati", "active-set"}; }

bool solver_needs_structure(const std::string& name) { return name == "riccati" || name == "active-set"; }

std::vector<std::string> SolverConfig::validate() const {
  std::vector<std::string> out;
  if (name == "admm") {
    prefixed(out, admm.validate());
  } else if (name == "ipm") {
    prefixed(out, ipm.validate());
  } else if (name == "riccati") {
    prefixed(out, riccati.validate());
  } else if (name == "active-set") {
    prefixed(out, active_set.validate());
  } else {
    out.push_back("controller.solver.name: unknown solver '" + name + "'; known: " + join(solver_names()));
  }
  return out;
}

std::vector<SettingInfo> solver_settings(const SolverConfig& c) {
  if (c.name == "admm") return read_fields(c.admm, admm_fields());
  if (c.name == "ipm") return read_fields(c.ipm, ipm_fields());
  if (c.name == "riccati") return read_fields(c.riccati, riccati_fields());
  if (c.name == "active-set") return read_fields(c.active_set, active_set_fields());
  return {};
}

void set_solver_setting(SolverConfig& c, const std::string& name, double value) {
  if (c.name == "admm") return write_field(c.admm, admm_fields(), c.name, name, value);
  if (c.name == "ipm") return write_field(c.ipm, ipm_fields(), c.name, name, value);
  if (c.name == "riccati") return write_field(c.riccati, riccati_fields(), c.name, name, value);
  if (c.name == "active-set") return write_field(c.active_set, active_set_fields(), c.name, name, value);
  throw InputError("controller.solver.name", "unknown solver '" + c.name + "'; known: " + join(solver_names()));
}

std::unique_ptr<QpSolver> make_solver(const SolverConfig& config, const MpcProblem* problem) {
  const auto problems = config.validate();
  if (!problems.empty()) {
    const std::string& first = problems.front();
    const auto colon = first.find(": ");
    throw InputError(first.substr(0, colon), colon == std::string::npos ? first : first.substr(colon + 2));
  }
  if (solver_needs_structure(config.name) && !problem)
    throw InputError("controller.solver", "solver '" + config.name +
                                              "' works on the MPC structure; use it through a session or controller");
  if (config.name == "ipm") return make_ipm_solver(config.ipm);
  if (config.name == "riccati") return make_riccati_solver(*problem, config.riccati);
  if (config.name == "active-set") return make_active_set_solver(*problem, config.active_set);
  return problem ? make_admm_solver(*problem, config.admm) : make_admm_solver(config.admm);
}

}  // namespace mpc
