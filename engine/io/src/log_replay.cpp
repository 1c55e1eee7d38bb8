// Replaying a robot log through an estimator, and through a session (its estimator, then its MPC).
#include "mpc/io/log_replay.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/estimation/estimator.hpp"
#include "mpc/model/integrator.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/log.hpp"
#include "mpc/sim/loop_estimator.hpp"
#include "mpc/sim/reference.hpp"
#include "mpc/sim/scenario.hpp"

namespace mpc {

namespace {

std::string where(const std::string& source, int line) { return source + ":" + std::to_string(line); }

}  // namespace

ReplayResult replay_estimator(const Log& log, const LogMapping& mapping, Estimator& est) {
  const std::string header_where = where(log.source, 1);
  auto resolve = [&](const std::vector<std::string>& names, const char* what) {
    std::vector<int> idx;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const int c = log.column_index(names[i]);
      if (c < 0) {
        std::string known;
        for (const auto& n : log.columns) known += (known.empty() ? "" : ", ") + n;
        throw InputError(header_where, "column '" + names[i] + "' not in the log (mapped to " + what + " " +
                                           std::to_string(i) + "); columns: " + known);
      }
      idx.push_back(c);
    }
    return idx;
  };
  const std::vector<int> ym = resolve(mapping.measurement, "measurement");
  const std::vector<int> um = resolve(mapping.input, "input");
  if (static_cast<int>(ym.size()) != est.ny())
    throw InputError("replay.measurement", "estimator takes " + std::to_string(est.ny()) + " measurements, mapping gives " +
                                               std::to_string(ym.size()));

  ReplayResult r;
  const int ns = log.samples();
  r.t = log.t;
  r.estimate = Eigen::MatrixXd::Zero(est.nx(), ns);
  r.accepted.assign(ns, 0);
  Eigen::VectorXd y(ym.size()), u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(um.size()));
  const int dropped0 = est.dropped();
  for (int k = 0; k < ns; ++k) {
    if (k > 0) {
      for (std::size_t j = 0; j < um.size(); ++j) {
        const double v = log.data(um[j], k - 1);
        if (std::isfinite(v)) u(j) = v;
        else ++r.held_inputs;
      }
      est.predict(u);
      const double dt = log.t(k) - log.t(k - 1);
      r.dt_min = k == 1 ? dt : std::min(r.dt_min, dt);
      r.dt_max = std::max(r.dt_max, dt);
    }
    for (std::size_t i = 0; i < ym.size(); ++i) y(i) = log.data(ym[i], k);
    r.accepted[k] = est.update(y) ? 1 : 0;
    r.estimate.col(k) = est.estimate();
  }
  r.dropped = est.dropped() - dropped0;
  return r;
}

}  // namespace mpc

// ---------------------------------------------------------------------------------------------
// Session replay and log generation

namespace mpc {

namespace {

/// Shortest round-trip text of v ("-0" written as "0").
std::string fmt_num(double v) {
  if (v == 0.0) v = 0.0;
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// Column names the session maps to the estimator's measurements (empty list = the measured
/// states' names) and inputs (empty = not logged).
std::vector<std::string> measurement_columns(const Scenario& sc, const LoopEstimator& le) {
  const auto& cols = sc.estimator.log.measurement;
  if (!cols.empty()) return cols;
  std::vector<std::string> out;
  for (int i : le.measured) out.push_back(sc.robot->state_names[static_cast<std::size_t>(i)]);
  return out;
}

/// u_ref window with the operating input added (as the Simulator does).
struct ReferenceWindow {
  std::unique_ptr<Reference> ref;
  Eigen::MatrixXd x_ref, u_ref;
  Eigen::VectorXd u_op;
  explicit ReferenceWindow(const Scenario& sc)
      : ref(make_reference(sc.reference, sc.robot->state_names, sc.robot->nu(), sc.source_dir)),
        x_ref(sc.problem.nx(), sc.problem.horizon + 1),
        u_ref(sc.problem.nu(), sc.problem.horizon),
        u_op(sc.plant->operating_input()) {}
  void sample(double t, double dt) {
    sample_window(*ref, t, dt, x_ref, u_ref);
    u_ref.colwise() += u_op;
  }
};

/// The session's MPC with its fallback law (as the Simulator builds it; one MPC even for a
/// decoupled session).
MpcController make_controller(const Scenario& sc) {
  return MpcController(sc.problem, make_solver(sc.solver, &sc.problem), sc.fallback);
}

}  // namespace

LogReplayReport replay_log(const Log& log, const Scenario& sc) {
  const EstimatorConfig& ec = sc.estimator;
  if (ec.kind == "none")
    throw InputError("estimator.kind", "replay-log runs the session's estimator over the log; the session has 'none'. "
                                       "Set estimator.kind to kf, ekf or mhe");
  LoopEstimator le = make_loop_estimator(sc);
  Estimator& est = *le.estimator;
  const MpcProblem& p = sc.problem;
  const int nx = p.nx(), nu = p.nu(), ny = le.ny(), ns = log.samples();
  const double dt = p.model.dt;

  LogReplayReport r;
  r.source = log.source;
  r.estimator = ec.kind;
  r.state_names = sc.robot->state_names;
  r.input_names = sc.robot->input_names;
  r.measurement_columns = measurement_columns(sc, le);
  r.input_columns = ec.log.input;
  r.dt = dt;
  r.samples = ns;
  r.truncated_last_line = log.truncated_last_line;
  if (ns == 0) throw InputError(where(log.source, 2), "the log has no samples");

  const std::string header_where = where(log.source, 1);
  if (ec.log.time != log.time_column)
    throw InputError(header_where, "time column is '" + log.time_column + "', the session's estimator.log.time says '" +
                                       ec.log.time + "'");
  auto resolve = [&](const std::vector<std::string>& names, const char* key) {
    std::vector<int> idx;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const int c = log.column_index(names[i]);
      if (c < 0) {
        std::string known;
        for (const auto& n : log.columns) known += (known.empty() ? "" : ", ") + n;
        throw InputError(header_where, "column '" + names[i] + "' not in the log (mapped by " + key + "[" +
                                           std::to_string(i) + "]); columns: " + known);
      }
      idx.push_back(c);
    }
    return idx;
  };
  const std::vector<int> ym = resolve(r.measurement_columns, "estimator.log.measurement");
  const std::vector<int> um = resolve(r.input_columns, "estimator.log.input");
  const bool have_u = !um.empty();

  r.t = log.t;
  r.x_hat.resize(nx, ns);
  r.x_ref.resize(nx, ns);
  r.accepted.assign(static_cast<std::size_t>(ns), 0);
  for (int k = 0; k < ns; ++k) {
    for (int c : ym) r.missing_values += std::isfinite(log.data(c, k)) ? 0 : 1;
    for (int c : um) r.missing_values += std::isfinite(log.data(c, k)) ? 0 : 1;
  }
  if (have_u) {
    r.u_logged.resize(nu, ns);
    for (int j = 0; j < nu; ++j) r.u_logged.row(j) = log.data.row(um[static_cast<std::size_t>(j)]);
  } else {
    r.warnings.push_back("estimator.log.input is empty: the estimator predicts with the operating input and the "
                         "MPC is not compared");
  }

  // Estimator pass: sample 0 update only; then predict(u_{k−1}) (held over missing), update(y_k).
  est.reset(le.x0, le.P0);
  Eigen::VectorXd u = sc.plant->operating_input(), y(ny);
  for (int k = 0; k < ns; ++k) {
    if (k > 0) {
      for (int j = 0; j < static_cast<int>(um.size()); ++j) {
        const double v = log.data(um[static_cast<std::size_t>(j)], k - 1);
        if (std::isfinite(v)) u(j) = v;
        else ++r.held_inputs;
      }
      est.predict(u);
      const double d = log.t(k) - log.t(k - 1);
      r.dt_min = k == 1 ? d : std::min(r.dt_min, d);
      r.dt_max = std::max(r.dt_max, d);
    }
    bool finite = true;
    for (int i = 0; i < ny; ++i) {
      y(i) = log.data(ym[static_cast<std::size_t>(i)], k);
      finite = finite && std::isfinite(y(i));
    }
    const bool ok = est.update(y);
    r.accepted[static_cast<std::size_t>(k)] = ok ? 1 : 0;
    if (!ok) {
      ++r.dropped;
      if (!finite) ++r.dropped_missing;
    }
    r.x_hat.col(k) = est.estimate();
  }
  if (ns >= 2 && (std::abs(r.dt_min - dt) > 0.01 * dt || std::abs(r.dt_max - dt) > 0.01 * dt))
    r.warnings.push_back("log sample spacing " + fmt_num(r.dt_min) + " .. " + fmt_num(r.dt_max) +
                         " s differs from controller.dt = " + fmt_num(dt) +
                         " s; the estimator and the MPC run at controller.dt per sample");

  // MPC pass on the estimates, the session's reference at t − t_0.
  ReferenceWindow win(sc);
  for (int k = 0; k < ns; ++k) {
    win.sample(log.t(k) - log.t(0), dt);
    r.x_ref.col(k) = win.x_ref.col(0);
  }
  if (have_u) {
    MpcController ctrl = make_controller(sc);
    r.u_new.resize(nu, ns);
    for (int k = 0; k < ns; ++k) {
      win.sample(log.t(k) - log.t(0), dt);
      const StepInfo& info = ctrl.step(r.x_hat.col(k), win.x_ref, win.u_ref);
      if (info.fallback) ++r.mpc_fallbacks;
      r.u_new.col(k) = ctrl.u0().cwiseMax(p.u_min).cwiseMin(p.u_max);
    }
    for (int j = 0; j < nu; ++j) {
      InputComparison c;
      c.name = r.input_names[static_cast<std::size_t>(j)];
      c.column = r.input_columns[static_cast<std::size_t>(j)];
      double s2 = 0.0;
      for (int k = 0; k < ns; ++k) {
        const double ul = r.u_logged(j, k);
        if (!std::isfinite(ul)) continue;
        const double d = std::abs(r.u_new(j, k) - ul);
        s2 += d * d;
        ++c.samples;
        if (d > c.max_abs || c.samples == 1) {
          c.max_abs = d;
          c.max_time = log.t(k);
        }
      }
      c.rms = c.samples > 0 ? std::sqrt(s2 / c.samples) : 0.0;
      r.inputs.push_back(c);
    }
  }
  for (const auto& w : r.warnings) log_warning(log.source + ": " + w);
  return r;
}

GeneratedLog generate_log(const Scenario& sc, const LogGenerationSettings& g) {
  const MpcProblem& p = sc.problem;
  const Plant& plant = *sc.plant;
  const int nx = p.nx(), nu = p.nu();
  const double dt = p.model.dt;
  const double duration = g.duration > 0.0 ? g.duration : sc.simulation.duration;
  if (!(duration > 0.0) || !std::isfinite(duration)) throw InputError("make-log.duration", "must be > 0");
  if (!(g.spike_rate >= 0.0)) throw InputError("make-log.spike_rate", "must be >= 0");
  if (!(g.wheel_radius > 0.0) || g.encoder_edges_per_rev < 1)
    throw InputError("make-log.encoder", "wheel radius and edges per revolution must be > 0");
  const int steps = static_cast<int>(std::llround(duration / dt));
  if (steps < 1) throw InputError("make-log.duration", "shorter than one control period");

  LoopEstimator le = make_loop_estimator(sc);
  const int ny = le.ny();
  const std::vector<std::string> ycols = measurement_columns(sc, le);
  std::vector<std::string> ucols = sc.estimator.log.input;
  if (ucols.empty())
    for (const auto& n : sc.robot->input_names) ucols.push_back("u_" + n);
  const bool tumbller = sc.robot->name == "tumbller";
  auto state_index = [&](const char* name) {
    for (std::size_t i = 0; i < sc.robot->state_names.size(); ++i)
      if (sc.robot->state_names[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int ix = state_index("x"), ith = state_index("theta"), ithd = state_index("theta_dot");

  GeneratedLog out;
  out.columns.push_back(sc.estimator.log.time);
  if (tumbller)
    for (const char* c : {"ax_raw", "az_raw", "gyro_raw", "wheel_angle"}) out.columns.emplace_back(c);
  for (const auto& c : ycols) out.columns.push_back(c);
  for (const auto& c : ucols) out.columns.push_back(c);
  for (const auto& n : sc.robot->state_names) out.columns.push_back("true_" + n);
  out.columns.emplace_back("true_spike");
  for (std::size_t i = 0; i < out.columns.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (out.columns[i] == out.columns[j])
        throw InputError("estimator.log", "column '" + out.columns[i] + "' would appear twice in the generated log");

  std::mt19937_64 rng(g.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // I²C corruption schedule: a Poisson process of rate spike_rate, at most one per sample, never sample 0.
  std::vector<char> spike(static_cast<std::size_t>(steps), 0);
  if (tumbller && g.spike_rate > 0.0) {
    double ts = 0.0;
    for (;;) {
      ts += -std::log(1.0 - u01(rng)) / g.spike_rate;
      const int k = static_cast<int>(std::ceil(ts / dt));
      if (k >= steps) break;
      if (k >= 1 && !spike[static_cast<std::size_t>(k)]) {
        spike[static_cast<std::size_t>(k)] = 1;
        out.spike_samples.push_back(k);
      }
    }
  }

  const DisturbanceConfig& dist = sc.simulation.disturbance;
  const int substeps = std::max(1, sc.simulation.substeps);
  MpcController ctrl = make_controller(sc);
  ReferenceWindow win(sc);
  Eigen::VectorXd x = sc.x0, xh = sc.x0, y(ny), u = Eigen::VectorXd::Zero(nu), ua(nu);
  Rk4 rk4(nx);
  if (le.estimator) le.estimator->reset(le.x0, le.P0);
  const double kInt16Min = -32768.0, kInt16Max = 32767.0;
  const double rad2deg = 180.0 / std::numbers::pi;
  const double enc_res = 2.0 * std::numbers::pi / g.encoder_edges_per_rev;
  double se = 0.0;

  std::string csv;
  for (std::size_t i = 0; i < out.columns.size(); ++i) csv += (i ? "," : "") + out.columns[i];
  csv += '\n';
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    // Sensors on the true state (fixed draw order: reproducible for a seed).
    double ax = 0, az = 0, gyro = 0, wheel = 0;
    if (tumbller) {
      const double th = x(ith), thd = x(ithd);
      ax = std::round(g.accel_counts_per_g * std::sin(th) + g.accel_bias_x + g.accel_noise_counts * n01(rng));
      az = std::round(g.accel_counts_per_g * std::cos(th) + g.accel_bias_z + g.accel_noise_counts * n01(rng));
      if (spike[static_cast<std::size_t>(k)]) az = std::round(g.spike_min + (g.spike_max - g.spike_min) * u01(rng));
      ax = std::clamp(ax, kInt16Min, kInt16Max);
      az = std::clamp(az, kInt16Min, kInt16Max);
      gyro = std::clamp(std::round((thd + g.gyro_bias + g.gyro_noise * n01(rng)) * rad2deg * g.gyro_counts_per_dps),
                        kInt16Min, kInt16Max);
      wheel = std::round(x(ix) / g.wheel_radius / enc_res) * enc_res;
    }
    for (int i = 0; i < ny; ++i) {
      const int si = le.measured[static_cast<std::size_t>(i)];
      if (tumbller && si == ix) y(i) = wheel * g.wheel_radius;
      else if (tumbller && si == ith) y(i) = std::atan2(ax, az);
      else if (tumbller && si == ithd) y(i) = gyro / g.gyro_counts_per_dps / rad2deg;
      else y(i) = x(si) + le.noise_std(i) * n01(rng);
    }
    // The robot's estimator and controller.
    if (le.estimator) {
      if (k > 0) le.estimator->predict(u);
      le.estimator->update(y);
      xh = le.estimator->estimate();
    } else {
      xh = x;
    }
    se += (xh - x).squaredNorm();
    win.sample(t, dt);
    ctrl.step(xh, win.x_ref, win.u_ref);
    u = ctrl.u0().cwiseMax(p.u_min).cwiseMin(p.u_max);

    csv += fmt_num(t);
    if (tumbller)
      for (double v : {ax, az, gyro, wheel}) csv += ',' + fmt_num(v);
    for (int i = 0; i < ny; ++i) csv += ',' + fmt_num(y(i));
    for (int j = 0; j < nu; ++j) csv += ',' + fmt_num(u(j));
    for (int i = 0; i < nx; ++i) csv += ',' + fmt_num(x(i));
    csv += spike[static_cast<std::size_t>(k)] ? ",1\n" : ",0\n";

    // The plant: command plus disturbances, held over the period (RK4).
    for (int j = 0; j < nu; ++j) {
      ua(j) = u(j) + g.input_noise_std * n01(rng);
      if (!dist.input_offset.empty()) ua(j) += dist.input_offset[static_cast<std::size_t>(j)];
      if (!dist.input_std.empty()) ua(j) += dist.input_std[static_cast<std::size_t>(j)] * n01(rng);
    }
    rk4.integrate_steps(
        [&](double ts, const Eigen::Ref<const Eigen::VectorXd>& xi, Eigen::Ref<Eigen::VectorXd> xdot) {
          plant.dynamics(ts, xi, ua, xdot);
        },
        t, dt / substeps, substeps, x);
    if (!dist.state_std.empty())
      for (int i = 0; i < nx; ++i) x(i) += dist.state_std[static_cast<std::size_t>(i)] * n01(rng);
    if (!x.allFinite())
      throw InputError("simulation", "the simulated robot diverged at t = " + fmt_num(t) + " s");
  }
  out.csv = std::move(csv);
  out.samples = steps;
  out.estimator_rmse = std::sqrt(se / (static_cast<double>(steps) * nx));
  return out;
}

void write_replay_csv(const LogReplayReport& r, std::ostream& out) {
  out << "t";
  for (const auto& n : r.state_names) out << ",x_hat." << n;
  for (const auto& n : r.state_names) out << ",ref." << n;
  const bool have_u = r.u_new.cols() == r.samples && r.samples > 0;
  if (have_u) {
    for (const auto& n : r.input_names) out << ",u_log." << n;
    for (const auto& n : r.input_names) out << ",u_new." << n;
  }
  out << ",accepted\n";
  for (int k = 0; k < r.samples; ++k) {
    out << fmt_num(r.t(k));
    for (Eigen::Index i = 0; i < r.x_hat.rows(); ++i) out << ',' << fmt_num(r.x_hat(i, k));
    for (Eigen::Index i = 0; i < r.x_ref.rows(); ++i) out << ',' << fmt_num(r.x_ref(i, k));
    if (have_u) {
      for (Eigen::Index j = 0; j < r.u_logged.rows(); ++j)
        out << ',' << (std::isfinite(r.u_logged(j, k)) ? fmt_num(r.u_logged(j, k)) : std::string("nan"));
      for (Eigen::Index j = 0; j < r.u_new.rows(); ++j) out << ',' << fmt_num(r.u_new(j, k));
    }
    out << ',' << (r.accepted[static_cast<std::size_t>(k)] ? 1 : 0) << '\n';
  }
}

Trace replay_trace(const LogReplayReport& r) {
  const int nx = static_cast<int>(r.state_names.size()), nu = static_cast<int>(r.input_names.size());
  const bool have_u = r.u_new.cols() == r.samples && r.samples > 0;
  Trace tr;
  tr.resize(r.samples, nx, have_u ? 2 * nu : nu, 0);
  tr.state_names = r.state_names;
  tr.input_names.clear();
  if (have_u) {
    for (const auto& n : r.input_names) tr.input_names.push_back(n + " logged");
    for (const auto& n : r.input_names) tr.input_names.push_back(n + " new");
  } else {
    tr.input_names = r.input_names;
  }
  tr.dt = r.dt;
  tr.t = r.t;
  tr.x = r.x_hat;
  tr.x_hat = r.x_hat;
  tr.x_ref = r.x_ref;
  if (have_u) {
    tr.u.topRows(nu) = r.u_logged.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; });
    tr.u.bottomRows(nu) = r.u_new;
  } else {
    tr.u.setZero();
  }
  return tr;
}

}  // namespace mpc
