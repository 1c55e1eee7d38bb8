#include "mpc/model/robot_model.hpp"

#include <cmath>

#include "mpc/common/error.hpp"

namespace mpc {

double ModelParameters::get(std::string_view name) const {
  for (const auto& p : items_)
    if (p.name == name) return p.value;
  throw InputError("model.parameters." + std::string(name), "unknown parameter");
}

void ModelParameters::set(std::string_view name, double value) {
  const std::string where = "model.parameters." + std::string(name);
  for (auto& p : items_) {
    if (p.name != name) continue;
    if (!std::isfinite(value)) throw InputError(where, "must be finite, got " + std::to_string(value));
    p.value = value;
    return;
  }
  std::string known;
  for (const auto& p : items_) known += (known.empty() ? "" : ", ") + p.name;
  throw InputError(where, "unknown parameter; this model has: " + known);
}

ContinuousModel linearize_numeric(const Plant& plant, const Eigen::VectorXd& x, const Eigen::VectorXd& u, double h) {
  const int nx = plant.nx(), nu = plant.nu();
  ContinuousModel m;
  m.A.resize(nx, nx);
  m.B.resize(nx, nu);
  Eigen::VectorXd fp(nx), fm(nx), xp = x, up = u;
  for (int j = 0; j < nx; ++j) {
    const double hj = h * std::max(1.0, std::abs(x(j)));
    xp(j) = x(j) + hj;
    plant.dynamics(0.0, xp, u, fp);
    xp(j) = x(j) - hj;
    plant.dynamics(0.0, xp, u, fm);
    xp(j) = x(j);
    m.A.col(j) = (fp - fm) / (2 * hj);
  }
  for (int j = 0; j < nu; ++j) {
    const double hj = h * std::max(1.0, std::abs(u(j)));
    up(j) = u(j) + hj;
    plant.dynamics(0.0, x, up, fp);
    up(j) = u(j) - hj;
    plant.dynamics(0.0, x, up, fm);
    up(j) = u(j);
    m.B.col(j) = (fp - fm) / (2 * hj);
  }
  Eigen::VectorXd f0(nx);
  plant.dynamics(0.0, x, u, f0);
  m.c = f0 - m.A * x - m.B * u;
  return m;
}

void ModelRegistry::add(std::unique_ptr<RobotModel> model) { models_.push_back(std::move(model)); }

const RobotModel* ModelRegistry::find(std::string_view name) const {
  for (const auto& m : models_)
    if (m->name == name) return m.get();
  return nullptr;
}

const RobotModel& ModelRegistry::get(std::string_view name, const std::string& where) const {
  if (const RobotModel* m = find(name)) return *m;
  std::string known;
  for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
  throw InputError(where, "unknown model '" + std::string(name) + "'; known models: " + known);
}

std::vector<std::string> ModelRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& m : models_) out.push_back(m->name);
  return out;
}

}  // namespace mpc
