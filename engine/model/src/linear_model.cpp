#include "mpc/model/linear_model.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include "mpc/common/error.hpp"

namespace mpc {
namespace {

void check_continuous(const ContinuousModel& m) {
  if (m.A.rows() != m.A.cols() || m.A.rows() == 0)
    throw InputError("model.A", "must be square and non-empty, got " + std::to_string(m.A.rows()) + "x" +
                                    std::to_string(m.A.cols()));
  if (m.B.rows() != m.A.rows())
    throw InputError("model.B", "expected " + std::to_string(m.A.rows()) + " rows (one per state), got " +
                                    std::to_string(m.B.rows()));
  if (m.c.size() != 0 && m.c.size() != m.A.rows())
    throw InputError("model.c",
                     "expected " + std::to_string(m.A.rows()) + " entries, got " + std::to_string(m.c.size()));
  if (!m.A.allFinite() || !m.B.allFinite() || (m.c.size() && !m.c.allFinite()))
    throw InputError("model", "A, B and c must be finite");
}

std::vector<std::string> default_names(const std::vector<std::string>& given, int n, const char* prefix) {
  if (static_cast<int>(given.size()) == n) return given;
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back(std::string(prefix) + std::to_string(i));
  return out;
}

}  // namespace

void LinearModel::validate() const {
  if (A.rows() != A.cols() || A.rows() == 0) throw InputError("model.A", "must be square and non-empty");
  if (B.rows() != A.rows()) throw InputError("model.B", "expected one row per state");
  if (c.size() != A.rows()) throw InputError("model.c", "expected one entry per state");
  if (!(dt > 0)) throw InputError("model.dt", "must be > 0");
  if (!A.allFinite() || !B.allFinite() || !c.allFinite()) throw InputError("model", "A, B and c must be finite");
  if (static_cast<int>(state_names.size()) != nx()) throw InputError("model.state_names", "expected one per state");
  if (static_cast<int>(input_names.size()) != nu()) throw InputError("model.input_names", "expected one per input");
}

Eigen::MatrixXd expm(const Eigen::MatrixXd& M) { return M.exp(); }

LinearModel discretize_zoh(const ContinuousModel& m, double dt) {
  check_continuous(m);
  if (!(dt > 0)) throw InputError("controller.dt", "must be > 0");
  const int nx = m.nx(), nu = m.nu();
  // Augmented generator: d/dt [x; u; 1] = [[A, B, c]; 0; 0] [x; u; 1] with u, 1 held constant.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nx + nu + 1, nx + nu + 1);
  G.topLeftCorner(nx, nx) = m.A;
  G.block(0, nx, nx, nu) = m.B;
  if (m.c.size()) G.block(0, nx + nu, nx, 1) = m.c;
  const Eigen::MatrixXd E = expm(G * dt);
  LinearModel d;
  d.A = E.topLeftCorner(nx, nx);
  d.B = E.block(0, nx, nx, nu);
  d.c = E.block(0, nx + nu, nx, 1);
  d.dt = dt;
  d.state_names = default_names(m.state_names, nx, "x");
  d.input_names = default_names(m.input_names, nu, "u");
  return d;
}

LinearModel discretize_euler(const ContinuousModel& m, double dt) {
  check_continuous(m);
  if (!(dt > 0)) throw InputError("controller.dt", "must be > 0");
  LinearModel d;
  d.A = Eigen::MatrixXd::Identity(m.nx(), m.nx()) + m.A * dt;
  d.B = m.B * dt;
  d.c = m.c.size() ? Eigen::VectorXd(m.c * dt) : Eigen::VectorXd::Zero(m.nx());
  d.dt = dt;
  d.state_names = default_names(m.state_names, m.nx(), "x");
  d.input_names = default_names(m.input_names, m.nu(), "u");
  return d;
}

}  // namespace mpc
