#include "mpc/solver_factory.hpp"

#include "mpc/error.hpp"

namespace mpc {

std::vector<std::string> solver_names() { return {"admm"}; }

std::vector<std::string> SolverConfig::validate() const {
  std::vector<std::string> out;
  if (name == "admm") {
    for (const auto& m : admm.validate()) {
      // AdmmSettings names its fields "admm.<field>"; in a session they live under settings.
      const std::string field = m.rfind("admm.", 0) == 0 ? m.substr(5) : m;
      out.push_back("controller.solver.settings." + field);
    }
  } else {
    std::string known;
    for (const auto& n : solver_names()) known += (known.empty() ? "" : ", ") + n;
    out.push_back("controller.solver.name: unknown solver '" + name + "'; known: " + known);
  }
  return out;
}

std::unique_ptr<QpSolver> make_solver(const SolverConfig& config) {
  auto problems = config.validate();
  if (!problems.empty()) {
    const std::string& first = problems.front();
    const auto colon = first.find(": ");
    throw InputError(first.substr(0, colon), colon == std::string::npos ? first : first.substr(colon + 2));
  }
  return make_admm_solver(config.admm);
}

}  // namespace mpc
