// Replaying a robot log through an estimator, and through a session (its estimator, then its MPC).
#include "mpc/io/log_replay.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/log.hpp"
#include "mpc/estimation/estimator.hpp"
#include "mpc/model/integrator.hpp"
#include "mpc/sim/loop_estimator.hpp"
#include "mpc/sim/reference.hpp"
#include "mpc/sim/scenario.hpp"

namespace mpc {

namespace {

std::string where(const std::string& source, int line) { return source + ":" + std::to_string(line); }

/// The log columns of `names`, in order. A name not in the log throws InputError("<file>:1")
/// naming it, how it was mapped (mapped(i) for names[i]) and the log's columns.
template <class Mapped>
std::vector<int> log_columns(const Log& log, const std::vector<std::string>& names, const Mapped& mapped) {
  std::vector<int> idx;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const int c = log.column_index(names[i]);
    if (c < 0) {
      std::string known;
      for (const auto& n : log.columns) known += (known.empty() ? "" : ", ") + n;
      throw InputError(where(log.source, 1),
                       "column '" + names[i] + "' not in the log (" + mapped(i) + "); columns: " + known);
    }
    idx.push_back(c);
  }
  return idx;
}

}  // namespace

ReplayResult replay_estimator(const Log& log, const LogMapping& mapping, Estimator& est) {
  auto mapped_to = [](const char* what) {
    return [what](std::size_t i) { return std::string("mapped to ") + what + " " + std::to_string(i); };
  };
  const std::vector<int> ym = log_columns(log, mapping.measurement, mapped_to("measurement"));
  const std::vector<int> um = log_columns(log, mapping.input, mapped_to("input"));
  if (static_cast<int>(ym.size()) != est.ny())
    throw InputError("replay.measurement", "estimator takes " + std::to_string(est.ny()) +
                                               " measurements, mapping gives " + std::to_string(ym.size()));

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
        if (std::isfinite(v))
          u(j) = v;
        else
          ++r.held_inputs;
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

/// The reference window the Simulator samples (u_ref over the operating input).
struct ReferenceWindow {
  std::unique_ptr<Reference> ref;
  Eigen::MatrixXd x_ref, u_ref;
  explicit ReferenceWindow(const Scenario& sc)
      : ref(make_scenario_reference(sc)),
        x_ref(sc.problem.nx(), sc.problem.horizon + 1),
        u_ref(sc.problem.nu(), sc.problem.horizon) {}
  void sample(double t, double dt) { sample_window(*ref, t, dt, x_ref, u_ref); }
};

/// The session's MPC with its fallback law (as the Simulator builds it; one MPC even for a
/// decoupled session).
MpcController make_controller(const Scenario& sc) {
  return MpcController(sc.problem, make_solver(sc.solver, &sc.problem), sc.fallback);
}

/// The report's description of the replay (names, columns, sizes), before any pass.
LogReplayReport start_report(const Log& log, const Scenario& sc, const LoopEstimator& le) {
  LogReplayReport r;
  r.source = log.source;
  r.estimator = sc.estimator.kind;
  r.state_names = sc.robot->state_names;
  r.input_names = sc.robot->input_names;
  r.measurement_columns = measurement_columns(sc, le);
  r.input_columns = sc.estimator.log.input;
  r.dt = sc.problem.model.dt;
  r.samples = log.samples();
  r.truncated_last_line = log.truncated_last_line;
  if (r.samples == 0) throw InputError(where(log.source, 2), "the log has no samples");
  if (sc.estimator.log.time != log.time_column)
    throw InputError(where(log.source, 1), "time column is '" + log.time_column +
                                               "', the session's estimator.log.time says '" + sc.estimator.log.time +
                                               "'");
  return r;
}

/// missing_values over the mapped columns, and u_logged (or the warning that there is none).
void read_logged_inputs(LogReplayReport& r, const Log& log, int nu, const std::vector<int>& ym,
                        const std::vector<int>& um) {
  for (int k = 0; k < r.samples; ++k) {
    for (int c : ym) r.missing_values += std::isfinite(log.data(c, k)) ? 0 : 1;
    for (int c : um) r.missing_values += std::isfinite(log.data(c, k)) ? 0 : 1;
  }
  if (!um.empty()) {
    r.u_logged.resize(nu, r.samples);
    for (int j = 0; j < nu; ++j) r.u_logged.row(j) = log.data.row(um[static_cast<std::size_t>(j)]);
  } else {
    r.warnings.push_back(
        "estimator.log.input is empty: the estimator predicts with the operating input and the "
        "MPC is not compared");
  }
}

/// The estimator pass: sample 0 update only; then predict(u_{k−1}) (held over missing),
/// update(y_k). Fills x_hat, accepted, the drop counts, held_inputs and the log spacing.
void estimate_over_log(LogReplayReport& r, const Log& log, const Scenario& sc, LoopEstimator& le,
                       const std::vector<int>& ym, const std::vector<int>& um) {
  Estimator& est = *le.estimator;
  const int ny = le.ny();
  est.reset(le.x0, le.P0);
  Eigen::VectorXd u = sc.plant->operating_input(), y(ny);
  for (int k = 0; k < r.samples; ++k) {
    if (k > 0) {
      for (int j = 0; j < static_cast<int>(um.size()); ++j) {
        const double v = log.data(um[static_cast<std::size_t>(j)], k - 1);
        if (std::isfinite(v))
          u(j) = v;
        else
          ++r.held_inputs;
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
  const double dt = r.dt;
  if (r.samples >= 2 && (std::abs(r.dt_min - dt) > 0.01 * dt || std::abs(r.dt_max - dt) > 0.01 * dt))
    r.warnings.push_back("log sample spacing " + fmt_num(r.dt_min) + " .. " + fmt_num(r.dt_max) +
                         " s differs from controller.dt = " + fmt_num(dt) +
                         " s; the estimator and the MPC run at controller.dt per sample");
}

/// The MPC pass: the session's MPC on x̂_k with the reference at t_k − t_0 (u_new, clamped to
/// the input bounds; mpc_fallbacks).
void rerun_mpc(LogReplayReport& r, const Log& log, const Scenario& sc, ReferenceWindow& win) {
  const MpcProblem& p = sc.problem;
  MpcController ctrl = make_controller(sc);
  r.u_new.resize(p.nu(), r.samples);
  for (int k = 0; k < r.samples; ++k) {
    win.sample(log.t(k) - log.t(0), r.dt);
    const StepInfo& info = ctrl.step(r.x_hat.col(k), win.x_ref, win.u_ref);
    if (info.fallback) ++r.mpc_fallbacks;
    r.u_new.col(k) = ctrl.u0().cwiseMax(p.u_min).cwiseMin(p.u_max);
  }
}

/// Per input: the RMS and largest difference of u_new to the logged command (NaN skipped).
void compare_inputs(LogReplayReport& r, const Log& log, int nu) {
  for (int j = 0; j < nu; ++j) {
    InputComparison c;
    c.name = r.input_names[static_cast<std::size_t>(j)];
    c.column = r.input_columns[static_cast<std::size_t>(j)];
    double s2 = 0.0;
    for (int k = 0; k < r.samples; ++k) {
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

}  // namespace

LogReplayReport replay_log(const Log& log, const Scenario& sc) {
  if (sc.estimator.kind == "none")
    throw InputError("estimator.kind",
                     "replay-log runs the session's estimator over the log; the session has 'none'. "
                     "Set estimator.kind to kf, ekf or mhe");
  LoopEstimator le = make_loop_estimator(sc);
  LogReplayReport r = start_report(log, sc, le);
  auto mapped_by = [](const char* key) {
    return [key](std::size_t i) { return std::string("mapped by ") + key + "[" + std::to_string(i) + "]"; };
  };
  const std::vector<int> ym = log_columns(log, r.measurement_columns, mapped_by("estimator.log.measurement"));
  const std::vector<int> um = log_columns(log, r.input_columns, mapped_by("estimator.log.input"));
  const int nx = sc.problem.nx();
  r.t = log.t;
  r.x_hat.resize(nx, r.samples);
  r.x_ref.resize(nx, r.samples);
  r.accepted.assign(static_cast<std::size_t>(r.samples), 0);
  read_logged_inputs(r, log, sc.problem.nu(), ym, um);
  estimate_over_log(r, log, sc, le, ym, um);
  ReferenceWindow win(sc);
  for (int k = 0; k < r.samples; ++k) {
    win.sample(log.t(k) - log.t(0), r.dt);
    r.x_ref.col(k) = win.x_ref.col(0);
  }
  if (!um.empty()) {
    rerun_mpc(r, log, sc, win);
    compare_inputs(r, log, sc.problem.nu());
  }
  for (const auto& w : r.warnings) log_warning(log.source + ": " + w);
  return r;
}

namespace {

/// Control periods of the generated log (settings checked; duration 0 = the session's).
int generated_steps(const Scenario& sc, const LogGenerationSettings& g) {
  const double duration = g.duration > 0.0 ? g.duration : sc.simulation.duration;
  if (!(duration > 0.0) || !std::isfinite(duration)) throw InputError("make-log.duration", "must be > 0");
  if (!(g.spike_rate >= 0.0)) throw InputError("make-log.spike_rate", "must be >= 0");
  if (!(g.wheel_radius > 0.0) || g.encoder_edges_per_rev < 1)
    throw InputError("make-log.encoder", "wheel radius and edges per revolution must be > 0");
  const int steps = static_cast<int>(std::llround(duration / sc.problem.model.dt));
  if (steps < 1) throw InputError("make-log.duration", "shorter than one control period");
  return steps;
}

bool is_tumbller(const Scenario& sc) { return sc.robot->name == "tumbller"; }

/// The generated log's header (see generate_log); throws InputError("estimator.log") if a name
/// would appear twice.
std::vector<std::string> generated_columns(const Scenario& sc, const LoopEstimator& le) {
  std::vector<std::string> ucols = sc.estimator.log.input;
  if (ucols.empty())
    for (const auto& n : sc.robot->input_names) ucols.push_back("u_" + n);
  std::vector<std::string> columns;
  columns.push_back(sc.estimator.log.time);
  if (is_tumbller(sc))
    for (const char* c : {"ax_raw", "az_raw", "gyro_raw", "wheel_angle"}) columns.emplace_back(c);
  for (const auto& c : measurement_columns(sc, le)) columns.push_back(c);
  for (const auto& c : ucols) columns.push_back(c);
  for (const auto& n : sc.robot->state_names) columns.push_back("true_" + n);
  columns.emplace_back("true_spike");
  for (std::size_t i = 0; i < columns.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (columns[i] == columns[j])
        throw InputError("estimator.log", "column '" + columns[i] + "' would appear twice in the generated log");
  return columns;
}

/// Tumbller raw sensor readings of one sample (zeros for other robots).
struct RawSensors {
  double ax = 0, az = 0, gyro = 0, wheel = 0;
};

/// The robot generate_log simulates: its sensors and its plant with disturbances, all drawing
/// from one generator seeded with settings.seed in a fixed order, so a seed gives one log.
class SimulatedRobot {
 public:
  SimulatedRobot(const Scenario& sc, const LogGenerationSettings& g, const LoopEstimator& le)
      : sc_(sc), g_(g), le_(le), tumbller_(is_tumbller(sc)), rng_(g.seed), rk4_(sc.problem.nx()), ua_(sc.problem.nu()) {
    ix_ = state_index("x");
    ith_ = state_index("theta");
    ithd_ = state_index("theta_dot");
  }

  /// I²C corruption schedule: a Poisson process of rate spike_rate, at most one per sample,
  /// never sample 0. Returns a flag per sample and appends the corrupted ones to `samples`.
  std::vector<char> schedule_spikes(int steps, std::vector<int>& samples) {
    std::vector<char> spike(static_cast<std::size_t>(steps), 0);
    if (!tumbller_ || !(g_.spike_rate > 0.0)) return spike;
    const double dt = sc_.problem.model.dt;
    double ts = 0.0;
    for (;;) {
      ts += -std::log(1.0 - u01_(rng_)) / g_.spike_rate;
      const int k = static_cast<int>(std::ceil(ts / dt));
      if (k >= steps) break;
      if (k >= 1 && !spike[static_cast<std::size_t>(k)]) {
        spike[static_cast<std::size_t>(k)] = 1;
        samples.push_back(k);
      }
    }
    return spike;
  }

  /// The IMU (accelerometer a_x, a_z and gyro in int16 counts, a_z replaced on a spike) and the
  /// wheel encoder angle on the true state x.
  RawSensors read_raw(const Eigen::VectorXd& x, bool spike) {
    RawSensors s;
    if (!tumbller_) return s;
    const double th = x(ith_), thd = x(ithd_);
    s.ax = std::round(g_.accel_counts_per_g * std::sin(th) + g_.accel_bias_x + g_.accel_noise_counts * n01_(rng_));
    s.az = std::round(g_.accel_counts_per_g * std::cos(th) + g_.accel_bias_z + g_.accel_noise_counts * n01_(rng_));
    if (spike) s.az = std::round(g_.spike_min + (g_.spike_max - g_.spike_min) * u01_(rng_));
    s.ax = std::clamp(s.ax, kInt16Min, kInt16Max);
    s.az = std::clamp(s.az, kInt16Min, kInt16Max);
    s.gyro =
        std::clamp(std::round((thd + g_.gyro_bias + g_.gyro_noise * n01_(rng_)) * kRad2Deg * g_.gyro_counts_per_dps),
                   kInt16Min, kInt16Max);
    const double enc_res = 2.0 * std::numbers::pi / g_.encoder_edges_per_rev;
    s.wheel = std::round(x(ix_) / g_.wheel_radius / enc_res) * enc_res;
    return s;
  }

  /// y: the measured states in state units, from the raw readings (Tumbller's x, theta,
  /// theta_dot) or as the true state plus white noise of measurement_noise.
  void measure(const Eigen::VectorXd& x, const RawSensors& raw, Eigen::VectorXd& y) {
    for (int i = 0; i < le_.ny(); ++i) {
      const int si = le_.measured[static_cast<std::size_t>(i)];
      if (tumbller_ && si == ix_)
        y(i) = raw.wheel * g_.wheel_radius;
      else if (tumbller_ && si == ith_)
        y(i) = std::atan2(raw.ax, raw.az);
      else if (tumbller_ && si == ithd_)
        y(i) = raw.gyro / g_.gyro_counts_per_dps / kRad2Deg;
      else
        y(i) = x(si) + le_.noise_std(i) * n01_(rng_);
    }
  }

  /// One log line: t, raw readings (Tumbller), y, the command u, the true state, the spike flag.
  void write_row(std::string& csv, double t, const RawSensors& raw, const Eigen::VectorXd& y, const Eigen::VectorXd& u,
                 const Eigen::VectorXd& x, bool spike) const {
    csv += fmt_num(t);
    if (tumbller_)
      for (double v : {raw.ax, raw.az, raw.gyro, raw.wheel}) csv += ',' + fmt_num(v);
    for (Eigen::Index i = 0; i < y.size(); ++i) csv += ',' + fmt_num(y(i));
    for (Eigen::Index j = 0; j < u.size(); ++j) csv += ',' + fmt_num(u(j));
    for (Eigen::Index i = 0; i < x.size(); ++i) csv += ',' + fmt_num(x(i));
    csv += spike ? ",1\n" : ",0\n";
  }

  /// The plant over [t, t + dt): command u plus input noise and simulation.disturbance, held
  /// (RK4, simulation.substeps steps), then the state noise. Throws InputError("simulation")
  /// if the state diverges.
  void advance(double t, const Eigen::VectorXd& u, Eigen::VectorXd& x) {
    const DisturbanceConfig& dist = sc_.simulation.disturbance;
    const int substeps = std::max(1, sc_.simulation.substeps);
    const double dt = sc_.problem.model.dt;
    for (Eigen::Index j = 0; j < u.size(); ++j) {
      const auto uj = static_cast<std::size_t>(j);
      ua_(j) = u(j) + g_.input_noise_std * n01_(rng_);
      if (!dist.input_offset.empty()) ua_(j) += dist.input_offset[uj];
      if (!dist.input_std.empty()) ua_(j) += dist.input_std[uj] * n01_(rng_);
    }
    const Plant& plant = *sc_.plant;
    rk4_.integrate_steps([&](double ts, const Eigen::Ref<const Eigen::VectorXd>& xi,
                             Eigen::Ref<Eigen::VectorXd> xdot) { plant.dynamics(ts, xi, ua_, xdot); },
                         t, dt / substeps, substeps, x);
    if (!dist.state_std.empty())
      for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += dist.state_std[static_cast<std::size_t>(i)] * n01_(rng_);
    if (!x.allFinite()) throw InputError("simulation", "the simulated robot diverged at t = " + fmt_num(t) + " s");
  }

 private:
  static constexpr double kInt16Min = -32768.0, kInt16Max = 32767.0;
  static constexpr double kRad2Deg = 180.0 / std::numbers::pi;

  int state_index(const char* name) const {
    for (std::size_t i = 0; i < sc_.robot->state_names.size(); ++i)
      if (sc_.robot->state_names[i] == name) return static_cast<int>(i);
    return -1;
  }

  const Scenario& sc_;
  const LogGenerationSettings& g_;
  const LoopEstimator& le_;
  bool tumbller_;
  int ix_ = -1, ith_ = -1, ithd_ = -1;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  std::uniform_real_distribution<double> u01_{0.0, 1.0};
  Rk4 rk4_;
  Eigen::VectorXd ua_;
};

}  // namespace

GeneratedLog generate_log(const Scenario& sc, const LogGenerationSettings& g) {
  const MpcProblem& p = sc.problem;
  const double dt = p.model.dt;
  const int steps = generated_steps(sc, g);
  LoopEstimator le = make_loop_estimator(sc);
  GeneratedLog out;
  out.columns = generated_columns(sc, le);
  SimulatedRobot robot(sc, g, le);
  const std::vector<char> spike = robot.schedule_spikes(steps, out.spike_samples);

  MpcController ctrl = make_controller(sc);
  ReferenceWindow win(sc);
  Eigen::VectorXd x = sc.x0, xh = sc.x0, y(le.ny()), u = Eigen::VectorXd::Zero(p.nu());
  if (le.estimator) le.estimator->reset(le.x0, le.P0);
  double se = 0.0;
  std::string csv;
  for (std::size_t i = 0; i < out.columns.size(); ++i) csv += (i ? "," : "") + out.columns[i];
  csv += '\n';
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const bool spiked = spike[static_cast<std::size_t>(k)] != 0;
    // Sensors on the true state (fixed draw order: reproducible for a seed).
    const RawSensors raw = robot.read_raw(x, spiked);
    robot.measure(x, raw, y);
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
    robot.write_row(csv, t, raw, y, u, x, spiked);
    robot.advance(t, u, x);
  }
  out.csv = std::move(csv);
  out.samples = steps;
  out.estimator_rmse = std::sqrt(se / (static_cast<double>(steps) * p.nx()));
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
