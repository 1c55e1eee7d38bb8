#include "mpc/solvers/solver_factory.hpp"

#include <cmath>
#include <variant>

#include "mpc/common/error.hpp"
#include "solver_base.hpp"

namespace mpc {
namespace {

template <class S>
struct Field {
  const char* name;
  std::variant<double S::*, int S::*, bool S::*> member;
  const char* description;  ///< one line for the GUI's tooltip
};

// One table per solver: the settings a session file may set, in the order they are written.
const std::vector<Field<AdmmSettings>>& admm_fields() {
  using S = AdmmSettings;
  static const std::vector<Field<S>> f = {
      {"rho", &S::rho, "ADMM step size; adapted during the solve when adaptive_rho is on"},
      {"sigma", &S::sigma, "primal regularization of the linear system (keeps it definite)"},
      {"alpha", &S::alpha, "over-relaxation of the iterates, in (0, 2); 1.6 is the usual choice"},
      {"eps_abs", &S::eps_abs, "absolute tolerance of the primal and dual residual tests"},
      {"eps_rel", &S::eps_rel, "relative tolerance of the residual tests (scaled by the iterate norms)"},
      {"eps_prim_inf", &S::eps_prim_inf, "tolerance of the primal infeasibility certificate"},
      {"eps_dual_inf", &S::eps_dual_inf, "tolerance of the dual infeasibility (unboundedness) certificate"},
      {"max_iter", &S::max_iter, "iteration limit of one solve; the best iterate is returned with max_iterations"},
      {"check_interval", &S::check_interval,
       "iterations between termination checks (a check costs a few matrix-vector products)"},
      {"time_limit", &S::time_limit, "wall-time limit of one solve in seconds; 0 = none"},
      {"warm_start", &S::warm_start, "start each solve from the previous solution"},
      {"adaptive_rho", &S::adaptive_rho, "re-estimate rho from the residual balance (refactors only when it changes)"},
      {"scaling_iterations", &S::scaling_iterations, "Ruiz equilibration passes on the KKT matrix; 0 = no scaling"},
      {"adaptive_rho_interval", &S::adaptive_rho_interval, "iterations between rho estimates"},
      {"adaptive_rho_tolerance", &S::adaptive_rho_tolerance,
       "refactor only when the new rho differs by more than this factor"},
      {"polish", &S::polish, "after a solve, re-solve the equality QP on the guessed active set for exact digits"},
      {"polish_delta", &S::polish_delta, "regularization of the polishing system and its activity threshold"},
      {"polish_refine_iter", &S::polish_refine_iter, "iterative-refinement passes of the polishing solve"},
      {"polish_corrections", &S::polish_corrections,
       "active-set corrections of a rejected early polishing point (each a factorization)"},
      {"shift_warm_start", &S::shift_warm_start,
       "MPC only: warm start from the previous solution shifted by one stage"},
      {"drop_free_rows", &S::drop_free_rows, "leave rows free on both sides out of the iteration"},
      {"stage_solver_min_block", &S::stage_solver_min_block,
       "MPC only: block Cholesky over the stages when nx + nu is at least this (0 = always)"},
      {"anderson_memory", &S::anderson_memory, "Anderson acceleration memory (past steps combined); 0 = off"},
      {"early_polish", &S::early_polish, "try polishing during the solve once the residuals are near the tolerance"},
      {"early_polish_factor", &S::early_polish_factor, "how near: residuals within this factor of the tolerances"},
      {"early_polish_max", &S::early_polish_max, "early polishing attempts per solve"},
      {"warm_polish", &S::warm_polish, "a warm-started solve tries polishing (with corrections) at its first check"},
  };
  return f;
}

const std::vector<Field<IpmSettings>>& ipm_fields() {
  using S = IpmSettings;
  static const std::vector<Field<S>> f = {
      {"eps_abs", &S::eps_abs, "absolute tolerance of the primal, dual and duality-gap tests"},
      {"eps_rel", &S::eps_rel, "relative tolerance of those tests"},
      {"max_iter", &S::max_iter, "iteration limit of one solve"},
      {"time_limit", &S::time_limit, "wall-time limit of one solve in seconds; 0 = none"},
      {"step_fraction", &S::step_fraction, "fraction of the step to the boundary taken, in (0, 1]"},
      {"warm_start", &S::warm_start, "start from the previous solution (interior points gain little from it)"},
      {"scaling_iterations", &S::scaling_iterations, "Ruiz equilibration passes; 0 = no scaling"},
      {"polish", &S::polish,
       "at a limit or a stall, solve the equality QP on the guessed active set and keep it if better"},
  };
  return f;
}

const std::vector<Field<RiccatiSettings>>& riccati_fields() {
  using S = RiccatiSettings;
  static const std::vector<Field<S>> f = {
      {"eps_abs", &S::eps_abs, "absolute tolerance of stationarity, feasibility and complementarity"},
      {"eps_rel", &S::eps_rel, "relative part of the stationarity and feasibility tests"},
      {"eps_gap", &S::eps_gap, "duality gap relative to the objective: the relative objective accuracy"},
      {"max_iter", &S::max_iter, "iteration limit of one solve"},
      {"time_limit", &S::time_limit, "wall-time limit of one solve in seconds; 0 = none"},
      {"step_fraction", &S::step_fraction, "fraction of the step to the boundary taken, in (0, 1)"},
      {"warm_start", &S::warm_start, "start from the previous solution shifted by one stage"},
      {"polish", &S::polish, "once the active-set guess settles, solve with those boxes held and stop if exact"},
  };
  return f;
}

const std::vector<Field<ActiveSetSettings>>& active_set_fields() {
  using S = ActiveSetSettings;
  static const std::vector<Field<S>> f = {
      {"max_iter", &S::max_iter, "working-set changes (adds and drops) per solve"},
      {"tolerance", &S::tolerance, "constraint violation and multiplier-sign tolerance, in the constraint units"},
      {"time_limit", &S::time_limit, "wall-time limit of one solve in seconds; 0 = none"},
      {"hot_start", &S::hot_start, "start from the previous working set and its factorization"},
  };
  return f;
}

template <class S>
std::vector<SettingInfo> read_fields(const S& s, const std::vector<Field<S>>& fields) {
  std::vector<SettingInfo> out;
  for (const auto& f : fields) {
    SettingInfo info;
    info.name = f.name;
    info.description = f.description;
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
  detail::throw_if_invalid(config.validate());
  if (solver_needs_structure(config.name) && !problem)
    throw InputError("controller.solver",
                     "solver '" + config.name + "' works on the MPC structure; use it through a session or controller");
  if (config.name == "ipm") return make_ipm_solver(config.ipm);
  if (config.name == "riccati") return make_riccati_solver(*problem, config.riccati);
  if (config.name == "active-set") return make_active_set_solver(*problem, config.active_set);
  return problem ? make_admm_solver(*problem, config.admm) : make_admm_solver(config.admm);
}

}  // namespace mpc
