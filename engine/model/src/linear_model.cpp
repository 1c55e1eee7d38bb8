#include "mpc/model/linear_model.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <cstdio>
#include <unsupported/Eigen/MatrixFunctions>

#include "mpc/common/error.hpp"

namespace mpc {
namespace {

std::string dims(Eigen::Index rows, Eigen::Index cols) { return std::to_string(rows) + "x" + std::to_string(cols); }

/// C (ny x nx), D (ny x nu, or empty when D_may_be_empty) and the output names (ny, or none when
/// names_may_be_empty) of a model with nx states and nu inputs.
void check_outputs(const Eigen::MatrixXd& C, const Eigen::MatrixXd& D, const std::vector<std::string>& names,
                   Eigen::Index nx, Eigen::Index nu, bool D_may_be_empty, bool names_may_be_empty) {
  const Eigen::Index ny = C.rows();
  if (C.size() == 0) {
    if (C.rows() != 0 && nx != 0)
      throw InputError("model.C", "expected " + std::to_string(nx) + " columns (one per state), got 0");
    if (D.size() != 0) throw InputError("model.D", "given without C: give C (outputs x states) too, or no D");
    if (!names.empty()) throw InputError("model.output_names", "given without C: the model has no outputs");
    return;
  }
  if (C.cols() != nx)
    throw InputError("model.C",
                     "expected " + std::to_string(nx) + " columns (one per state), got " + std::to_string(C.cols()));
  if (!C.allFinite()) throw InputError("model.C", "must be finite");
  if (D.size() == 0 && D_may_be_empty) {
    // D = 0
  } else if (D.size() == 0) {
    throw InputError("model.D",
                     "expected a " + dims(ny, nu) + " matrix (outputs x inputs; zeros without feedthrough), got none");
  } else if (D.rows() != ny) {
    throw InputError(
        "model.D", "expected " + std::to_string(ny) + " rows (one per output, as C), got " + std::to_string(D.rows()));
  } else if (D.cols() != nu) {
    throw InputError("model.D",
                     "expected " + std::to_string(nu) + " columns (one per input), got " + std::to_string(D.cols()));
  } else if (!D.allFinite()) {
    throw InputError("model.D", "must be finite");
  }
  if (!(names.empty() && names_may_be_empty) && static_cast<Eigen::Index>(names.size()) != ny)
    throw InputError("model.output_names", "expected " + std::to_string(ny) + " (one per output, as C's rows), got " +
                                               std::to_string(names.size()));
}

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
  check_outputs(m.C, m.D, m.output_names, m.A.rows(), m.B.cols(), true, true);
}

void check_dt(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw InputError("controller.dt", "must be a finite number > 0");
}

std::vector<std::string> default_names(const std::vector<std::string>& given, int n, const char* prefix) {
  if (static_cast<int>(given.size()) == n) return given;
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back(std::string(prefix) + std::to_string(i));
  return out;
}

/// The discrete model's sample time, names and outputs (C, D as given, D = 0 when empty);
/// A, B, c are the caller's.
LinearModel discrete_frame(const ContinuousModel& m, double dt) {
  LinearModel d;
  d.dt = dt;
  d.state_names = default_names(m.state_names, m.nx(), "x");
  d.input_names = default_names(m.input_names, m.nu(), "u");
  if (m.ny() > 0) {
    d.C = m.C;
    d.D = m.D.size() ? m.D : Eigen::MatrixXd::Zero(m.ny(), m.nu());
    d.output_names = default_names(m.output_names, m.ny(), "y");
  }
  return d;
}

constexpr const char* kNames[] = {"zoh", "euler", "tustin", "foh"};

}  // namespace

void LinearModel::validate() const {
  if (A.rows() != A.cols() || A.rows() == 0) throw InputError("model.A", "must be square and non-empty");
  if (B.rows() != A.rows()) throw InputError("model.B", "expected one row per state");
  if (c.size() != A.rows()) throw InputError("model.c", "expected one entry per state");
  if (!(dt > 0)) throw InputError("model.dt", "must be > 0");
  if (!A.allFinite() || !B.allFinite() || !c.allFinite()) throw InputError("model", "A, B and c must be finite");
  if (static_cast<int>(state_names.size()) != nx()) throw InputError("model.state_names", "expected one per state");
  if (static_cast<int>(input_names.size()) != nu()) throw InputError("model.input_names", "expected one per input");
  check_outputs(C, D, output_names, A.rows(), B.cols(), false, false);
  if (hold_offset.size() != 0 && (hold_offset.rows() != A.rows() || hold_offset.cols() != B.cols()))
    throw InputError("model.hold_offset", "expected " + dims(A.rows(), B.cols()) + " (states x inputs), got " +
                                              dims(hold_offset.rows(), hold_offset.cols()));
}

const char* discretization_name(Discretization d) { return kNames[static_cast<int>(d)]; }

Discretization parse_discretization(const std::string& text, const std::string& where) {
  for (int i = 0; i < 4; ++i)
    if (text == kNames[i]) return static_cast<Discretization>(i);
  throw InputError(where, "expected one of zoh, euler, tustin, foh, got '" + text + "'");
}

namespace {

LinearModel discretize_by(const ContinuousModel& m, double dt, Discretization method) {
  switch (method) {
    case Discretization::zoh:
      return discretize_zoh(m, dt);
    case Discretization::euler:
      return discretize_euler(m, dt);
    case Discretization::tustin:
      return discretize_tustin(m, dt);
    case Discretization::foh:
      return discretize_foh(m, dt);
  }
  throw InputError("model.discretization", "unknown discretization");
}

}  // namespace

LinearModel discretize(const ContinuousModel& m, double dt, Discretization method) {
  LinearModel d = discretize_by(m, dt, method);
  if (d.A.allFinite() && d.B.allFinite() && d.c.allFinite()) return d;
  const double fastest = m.A.size() ? m.A.eigenvalues().cwiseAbs().maxCoeff() : 0.0;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%g s is too long to discretize this model (%s): the sampled matrices overflow (the fastest "
                "mode, |lambda| = %g 1/s, grows by e^(%g) in one period); shorten controller.dt",
                dt, discretization_name(method), fastest, fastest * dt);
  throw InputError("controller.dt", buf);
}

Eigen::MatrixXd expm(const Eigen::MatrixXd& M) { return M.exp(); }

LinearModel discretize_zoh(const ContinuousModel& m, double dt) {
  check_continuous(m);
  check_dt(dt);
  const int nx = m.nx(), nu = m.nu();
  // Augmented generator: d/dt [x; u; 1] = [[A, B, c]; 0; 0] [x; u; 1] with u, 1 held constant.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nx + nu + 1, nx + nu + 1);
  G.topLeftCorner(nx, nx) = m.A;
  G.block(0, nx, nx, nu) = m.B;
  if (m.c.size()) G.block(0, nx + nu, nx, 1) = m.c;
  const Eigen::MatrixXd E = expm(G * dt);
  LinearModel d = discrete_frame(m, dt);
  d.A = E.topLeftCorner(nx, nx);
  d.B = E.block(0, nx, nx, nu);
  d.c = E.block(0, nx + nu, nx, 1);
  return d;
}

LinearModel discretize_euler(const ContinuousModel& m, double dt) {
  check_continuous(m);
  check_dt(dt);
  LinearModel d = discrete_frame(m, dt);
  d.A = Eigen::MatrixXd::Identity(m.nx(), m.nx()) + m.A * dt;
  d.B = m.B * dt;
  d.c = m.c.size() ? Eigen::VectorXd(m.c * dt) : Eigen::VectorXd::Zero(m.nx());
  return d;
}

LinearModel discretize_tustin(const ContinuousModel& m, double dt) {
  check_continuous(m);
  check_dt(dt);
  const int nx = m.nx();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(nx, nx);
  const Eigen::MatrixXd M = I - m.A * (dt / 2);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(M);
  const double rcond = lu.rcond();
  LinearModel d = discrete_frame(m, dt);
  if (rcond > 1e-12) {
    d.A = lu.solve(I + m.A * (dt / 2));
    d.B = lu.solve(m.B * dt);
    d.c = m.c.size() ? Eigen::VectorXd(lu.solve(m.c * dt)) : Eigen::VectorXd::Zero(nx);
  }
  if (!(rcond > 1e-12) || !d.A.allFinite() || !d.B.allFinite() || !d.c.allFinite()) {
    // Name the eigenvalue of A nearest 2/dt, the one that makes I − A dt/2 singular.
    const Eigen::VectorXcd ev = m.A.eigenvalues();
    Eigen::Index k = 0;
    (ev.array() - std::complex<double>(2 / dt, 0)).abs().minCoeff(&k);
    char buf[160];
    std::snprintf(buf, sizeof buf, "A has the eigenvalue %.6g%+.6gi at 2/dt = %.6g", ev(k).real(), ev(k).imag(),
                  2 / dt);
    throw InputError("controller.dt", std::string("Tustin discretization: I - A dt/2 is singular (") + buf +
                                          "); choose another dt or another discretization (zoh, foh)");
  }
  return d;
}

LinearModel discretize_foh(const ContinuousModel& m, double dt) {
  check_continuous(m);
  check_dt(dt);
  const int nx = m.nx(), nu = m.nu();
  // Augmented generator times dt, on [x; v; w; 1] with v the interpolated input (v' = w/dt),
  // w = u[k+1] − u[k] and the constant 1 for c:
  //   [[A dt, B dt, 0, c dt], [0, 0, I, 0], [0, 0, 0, 0], [0, 0, 0, 0]].
  const int n = nx + 2 * nu + 1;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, n);
  G.topLeftCorner(nx, nx) = m.A * dt;
  G.block(0, nx, nx, nu) = m.B * dt;
  G.block(nx, nx + nu, nu, nu).setIdentity();
  if (m.c.size()) G.block(0, nx + 2 * nu, nx, 1) = m.c * dt;
  const Eigen::MatrixXd E = expm(G);
  const Eigen::MatrixXd Phi = E.topLeftCorner(nx, nx), Gamma1 = E.block(0, nx, nx, nu),
                        Gamma2 = E.block(0, nx + nu, nx, nu);
  LinearModel d = discrete_frame(m, dt);
  d.A = Phi;
  d.B = Gamma1 + (Phi - Eigen::MatrixXd::Identity(nx, nx)) * Gamma2;
  d.c = E.block(0, nx + 2 * nu, nx, 1);
  if (d.ny() > 0) d.D += d.C * Gamma2;
  d.hold_offset = Gamma2;
  return d;
}

}  // namespace mpc
