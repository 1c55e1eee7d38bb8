// Reference trajectories: scalar signals, paths (circle, spiral, out and back, racetrack), CSV tables.
#include "mpc/sim/reference.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "input_reference.hpp"
#include "mpc/common/csv.hpp"
#include "mpc/common/error.hpp"

namespace mpc {
namespace {

constexpr double kPi = 3.14159265358979323846;

// -----------------------------------------------------------------------------------------
// Kind table: the one place that says which parameters each kind takes (make_reference checks
// against it, reference_kind_info() hands it to the GUI).
// -----------------------------------------------------------------------------------------

ReferenceParamInfo req(const char* name, const char* unit, const char* description) {
  return {name, unit, true, description};
}
ReferenceParamInfo opt(const char* name, const char* unit, const char* description) {
  return {name, unit, false, description};
}

const char* const kCircleStates = "2 states (x, y) or 4 (x, y, vx, vy)";
const char* const kSpiralStates = "3 states (x, y, z) or 6 (x, y, z, vx, vy, vz)";
const char* const kOutAndBackStates = "1 state (x), 2 (x, y; or x, vx with axes: 1) or 4 (x, y, vx, vy)";
const char* const kRacetrackStates = "2 states (x, y) or 4 (x, y, vx, vy)";

std::vector<ReferenceKindInfo> build_kind_info() {
  const auto period = opt("period", "s", "time of one revolution (give period or omega)");
  const auto omega = opt("omega", "rad/s", "angular rate, > 0 counter-clockwise, < 0 clockwise (give period or omega)");
  const auto phase = opt("phase", "rad", "angle of the start point on the circle (default 0: +x of the centre)");
  const auto start = opt("time", "s", "start time; before it the reference rests at the start point (default 0)");
  return {
      {"constant", "", "every state at base", {}},
      {"sine",
       "state",
       "offset + amplitude sin(omega t + phase)",
       {req("amplitude", "", "peak deviation from offset"), req("omega", "rad/s", "angular frequency"),
        opt("phase", "rad", "phase at t = 0 (default 0)"), opt("offset", "", "centre value (default: base)")}},
      {"step",
       "state",
       "initial before time, initial + size after",
       {req("size", "", "height of the step"), opt("time", "s", "time of the step (default 0)"),
        opt("initial", "", "value before the step (default: base)")}},
      {"ramp",
       "state",
       "initial until time, then rising at slope until final",
       {req("slope", "1/s", "rate [state unit / s]"), opt("time", "s", "start of the ramp (default 0)"),
        opt("initial", "", "value before the ramp (default: base)"),
        opt("final", "", "value the ramp stops at (default: none)")}},
      {"square",
       "state",
       "offset ± amplitude, high first, from time on",
       {req("amplitude", "", "half the peak-to-peak height"), req("period", "s", "period, > 0"),
        opt("offset", "", "centre value (default: base)"), opt("time", "s", "start (default 0)")}},
      {"sawtooth",
       "state",
       "rises from offset − amplitude to offset + amplitude each period, from time on",
       {req("amplitude", "", "half the peak-to-peak height"), req("period", "s", "period, > 0"),
        opt("offset", "", "centre value (default: base)"), opt("time", "s", "start (default 0)")}},
      {"circle",
       std::string("states: ") + kCircleStates,
       "x = cx + radius cos(omega (t − time) + phase), y = cy + radius sin(...); velocities analytic",
       {req("radius", "m", "radius, > 0"), period, omega, opt("center_x", "m", "centre (default: base of the x state)"),
        opt("center_y", "m", "centre (default: base of the y state)"), phase, start}},
      {"spiral",
       std::string("states: ") + kSpiralStates,
       "circle in x, y while z rises at climb_rate from center_z; velocities analytic",
       {req("radius", "m", "radius, > 0"), period, omega, req("climb_rate", "m/s", "vertical speed (< 0 descends)"),
        opt("center_x", "m", "axis (default: base of the x state)"),
        opt("center_y", "m", "axis (default: base of the y state)"),
        opt("center_z", "m", "height at the start (default: base of the z state)"), phase, start}},
      {"out_and_back",
       std::string("states: ") + kOutAndBackStates,
       "out at speed for distance, dwell, back at speed to the start, rest there (piecewise linear)",
       {req("distance", "m", "length of the out leg (< 0: the other way)"),
        req("speed", "m/s", "speed on both legs, > 0"), opt("dwell", "s", "wait at the far end (default 0)"), start,
        opt("start_x", "m", "start point (default: base of the x state)"),
        opt("start_y", "m", "start point, 2 axes (default: base of the y state)"),
        opt("heading", "rad", "direction of the out leg, 2 axes (default 0: +x)"),
        opt("axes", "", "1 or 2; only needed for 2 states: 1 reads them as (x, vx) (default 2)")}},
      {"racetrack",
       std::string("states: ") + kRacetrackStates,
       "stadium (two straights, two semicircles of diameter width) at constant speed for laps, then an "
       "abrupt stop at the end point",
       {req("speed", "m/s", "speed along the track, > 0"), opt("length", "m", "overall length (default 6)"),
        opt("width", "m", "overall width = semicircle diameter, <= length (default 3)"),
        opt("laps", "", "laps before the stop, > 0, may be fractional (default 1)"),
        opt("start_x", "m", "start of the first straight (default: base of the x state)"),
        opt("start_y", "m", "start of the first straight (default: base of the y state)"), start}},
      {"csv",
       "file",
       "columns of a CSV file (time first, then columns named after states), linear in time, ends held",
       {opt("time", "s", "shift: the file's t = 0 is this session time (default 0)")}},
  };
}

const ReferenceKindInfo* find_kind(const std::string& kind) {
  for (const auto& k : reference_kind_info())
    if (k.kind == kind) return &k;
  return nullptr;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// -----------------------------------------------------------------------------------------
// Scalar kinds: one state driven by a signal, all others at base.
// -----------------------------------------------------------------------------------------

class ScalarReference : public Reference {
 public:
  ScalarReference(Eigen::VectorXd base, int index) : base_(std::move(base)), index_(index) {}
  void state(double t, Eigen::Ref<Eigen::VectorXd> r) const override {
    r = base_;
    if (index_ >= 0) r(index_) = signal(t);
  }

 protected:
  virtual double signal(double t) const = 0;

 private:
  Eigen::VectorXd base_;
  int index_;
};

class ConstantReference final : public ScalarReference {
 public:
  using ScalarReference::ScalarReference;

 private:
  double signal(double) const override { return 0.0; }
};

/// r(t) = offset + amplitude · sin(omega t + phase)
class SineReference final : public ScalarReference {
 public:
  SineReference(Eigen::VectorXd base, int index, double a, double w, double ph, double off)
      : ScalarReference(std::move(base), index), a_(a), w_(w), ph_(ph), off_(off) {}

 private:
  double signal(double t) const override { return off_ + a_ * std::sin(w_ * t + ph_); }
  double a_, w_, ph_, off_;
};

/// r(t) = initial for t < time, initial + size after.
class StepReference final : public ScalarReference {
 public:
  StepReference(Eigen::VectorXd base, int index, double size, double time, double initial)
      : ScalarReference(std::move(base), index), size_(size), time_(time), initial_(initial) {}

 private:
  double signal(double t) const override { return t < time_ ? initial_ : initial_ + size_; }
  double size_, time_, initial_;
};

/// r(t) = initial until `time`, then rising at `slope` [unit/s], held once it reaches `final`.
class RampReference final : public ScalarReference {
 public:
  RampReference(Eigen::VectorXd base, int index, double slope, double time, double initial, double final_value)
      : ScalarReference(std::move(base), index), slope_(slope), time_(time), initial_(initial), final_(final_value) {}

 private:
  double signal(double t) const override {
    if (t < time_) return initial_;
    const double r = initial_ + slope_ * (t - time_);
    return slope_ >= 0 ? std::min(r, final_) : std::max(r, final_);
  }
  double slope_, time_, initial_, final_;
};

/// Square wave offset ± amplitude with the given period, starting high at `time`; offset before.
class SquareReference final : public ScalarReference {
 public:
  SquareReference(Eigen::VectorXd base, int index, double a, double period, double off, double time)
      : ScalarReference(std::move(base), index), a_(a), period_(period), off_(off), time_(time) {}

 private:
  double signal(double t) const override {
    if (t < time_) return off_;
    const double phase = std::fmod(t - time_, period_) / period_;
    return off_ + (phase < 0.5 ? a_ : -a_);
  }
  double a_, period_, off_, time_;
};

/// Sawtooth rising from offset − amplitude to offset + amplitude each period, then jumping back.
class SawtoothReference final : public ScalarReference {
 public:
  SawtoothReference(Eigen::VectorXd base, int index, double a, double period, double off, double time)
      : ScalarReference(std::move(base), index), a_(a), period_(period), off_(off), time_(time) {}

 private:
  double signal(double t) const override {
    if (t < time_) return off_;
    const double phase = std::fmod(t - time_, period_) / period_;
    return off_ + a_ * (2.0 * phase - 1.0);
  }
  double a_, period_, off_, time_;
};

// -----------------------------------------------------------------------------------------
// Path kinds: a point p(t) in 1 to 3 axes (and its velocity ṗ(t)) written into the listed
// states [p_1..p_dim] or [p_1..p_dim, ṗ_1..ṗ_dim]; all other states at base.
// -----------------------------------------------------------------------------------------

using Vec3 = std::array<double, 3>;

class PathReference : public Reference {
 public:
  PathReference(Eigen::VectorXd base, const std::vector<int>& indices, int dim)
      : base_(std::move(base)), dim_(dim), with_velocity_(static_cast<int>(indices.size()) == 2 * dim) {
    for (std::size_t i = 0; i < indices.size(); ++i) index_[i] = indices[i];
  }
  void state(double t, Eigen::Ref<Eigen::VectorXd> r) const override {
    r = base_;
    Vec3 p{}, v{};
    eval(t, p, v);
    for (int i = 0; i < dim_; ++i) {
      r(index_[static_cast<std::size_t>(i)]) = p[static_cast<std::size_t>(i)];
      if (with_velocity_) r(index_[static_cast<std::size_t>(dim_ + i)]) = v[static_cast<std::size_t>(i)];
    }
  }

 protected:
  /// Position p(t) and velocity ṗ(t) in the path's axes.
  virtual void eval(double t, Vec3& p, Vec3& v) const = 0;

 private:
  Eigen::VectorXd base_;
  std::array<int, 6> index_{};
  int dim_;
  bool with_velocity_;
};

/// Circle (climb = 0, 2 axes) or rising spiral (3 axes), τ = max(t − time, 0), ϑ = ω τ + phase:
///   p = (cx + ρ cos ϑ, cy + ρ sin ϑ, cz + climb τ),  ṗ = (−ρ ω sin ϑ, ρ ω cos ϑ, climb) for τ > 0, 0 before.
class HelixReference final : public PathReference {
 public:
  HelixReference(Eigen::VectorXd base, const std::vector<int>& indices, int dim, double radius, double omega,
                 double phase, double time, Vec3 center, double climb)
      : PathReference(std::move(base), indices, dim),
        radius_(radius),
        omega_(omega),
        phase_(phase),
        time_(time),
        center_(center),
        climb_(climb) {}

 private:
  void eval(double t, Vec3& p, Vec3& v) const override {
    const double tau = std::max(t - time_, 0.0);
    const double th = omega_ * tau + phase_;
    const double c = std::cos(th), s = std::sin(th);
    p = {center_[0] + radius_ * c, center_[1] + radius_ * s, center_[2] + climb_ * tau};
    if (t > time_)
      v = {-radius_ * omega_ * s, radius_ * omega_ * c, climb_};
    else
      v = {0.0, 0.0, 0.0};
  }
  double radius_, omega_, phase_, time_;
  Vec3 center_;
  double climb_;
};

/// Out and back along the unit direction d from the start point p0, τ = t − time, T = |distance| / speed:
///   s(τ) = 0 (τ ≤ 0), speed τ (τ < T), distance (τ < T + dwell), distance − speed (τ − T − dwell)
///   (τ < 2T + dwell), 0 after (signed by distance);  p = p0 + s d, ṗ = ṡ d.
class OutAndBackReference final : public PathReference {
 public:
  OutAndBackReference(Eigen::VectorXd base, const std::vector<int>& indices, int dim, double distance, double speed,
                      double dwell, double time, Vec3 start, Vec3 direction)
      : PathReference(std::move(base), indices, dim),
        distance_(distance),
        speed_(distance < 0 ? -speed : speed),
        leg_(std::abs(distance) / speed),
        dwell_(dwell),
        time_(time),
        start_(start),
        dir_(direction) {}

 private:
  void eval(double t, Vec3& p, Vec3& v) const override {
    const double tau = t - time_;
    double s = 0.0, sd = 0.0;
    if (tau <= 0.0) {
    } else if (tau < leg_) {
      s = speed_ * tau;
      sd = speed_;
    } else if (tau < leg_ + dwell_) {
      s = distance_;
    } else if (tau < 2.0 * leg_ + dwell_) {
      s = distance_ - speed_ * (tau - leg_ - dwell_);
      sd = -speed_;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      p[i] = start_[i] + s * dir_[i];
      v[i] = sd * dir_[i];
    }
  }
  double distance_, speed_, leg_, dwell_, time_;
  Vec3 start_, dir_;
};

/// Stadium racetrack, counter-clockwise from the start point (sx, sy) along +x: straight of
/// length a = length − width, semicircle of radius ρ = width / 2 about (sx + a, sy + ρ), straight
/// back at y = sy + width, semicircle about (sx, sy + ρ). Arc length s = speed · (t − time),
/// clamped to [0, laps · (2a + 2πρ)]; at the end the reference stops abruptly (ṗ = 0).
class RacetrackReference final : public PathReference {
 public:
  RacetrackReference(Eigen::VectorXd base, const std::vector<int>& indices, double length, double width, double speed,
                     double laps, double time, double sx, double sy)
      : PathReference(std::move(base), indices, 2),
        straight_(length - width),
        rho_(width / 2),
        speed_(speed),
        time_(time),
        sx_(sx),
        sy_(sy) {
    lap_ = 2.0 * straight_ + 2.0 * kPi * rho_;
    total_ = laps * lap_;
  }

 private:
  void eval(double t, Vec3& p, Vec3& v) const override {
    const double s_run = speed_ * (t - time_);
    const bool moving = s_run > 0.0 && s_run < total_;
    const double s = std::clamp(s_run, 0.0, total_);
    const double m = std::max(std::fmod(s, lap_), 0.0);  // position on the lap (continuous across laps)
    double dx = 0.0, dy = 0.0;
    const double a = straight_, half = kPi * rho_;
    if (m < a) {
      p[0] = sx_ + m;
      p[1] = sy_;
      dx = 1.0;
    } else if (m < a + half) {
      const double th = (m - a) / rho_;
      p[0] = sx_ + a + rho_ * std::sin(th);
      p[1] = sy_ + rho_ - rho_ * std::cos(th);
      dx = std::cos(th);
      dy = std::sin(th);
    } else if (m < 2.0 * a + half) {
      p[0] = sx_ + a - (m - a - half);
      p[1] = sy_ + 2.0 * rho_;
      dx = -1.0;
    } else {
      const double th = (m - 2.0 * a - half) / rho_;
      p[0] = sx_ - rho_ * std::sin(th);
      p[1] = sy_ + rho_ + rho_ * std::cos(th);
      dx = -std::cos(th);
      dy = -std::sin(th);
    }
    p[2] = 0.0;
    const double sp = moving ? speed_ : 0.0;
    v = {sp * dx, sp * dy, 0.0};
  }
  double straight_, rho_, speed_, time_, sx_, sy_;
  double lap_ = 0.0, total_ = 0.0;
};

/// Samples (t_j, v_j) of some states from a CSV file: r_i(t) linear between samples,
/// r_i(t) = v_0 before t_0 and v_last after the last sample (t shifted by `time`).
class TableReference final : public Reference {
 public:
  TableReference(Eigen::VectorXd base, std::vector<int> indices, Eigen::VectorXd times, Eigen::MatrixXd values,
                 double shift)
      : base_(std::move(base)),
        index_(std::move(indices)),
        t_(std::move(times)),
        v_(std::move(values)),
        shift_(shift) {}
  void state(double t, Eigen::Ref<Eigen::VectorXd> r) const override {
    r = base_;
    const double tt = t - shift_;
    const Eigen::Index n = t_.size();
    Eigen::Index j = 0;
    double w = 0.0;
    if (tt >= t_(n - 1)) {
      j = n - 1;
    } else if (tt > t_(0)) {
      const double* first = t_.data();
      j = static_cast<Eigen::Index>(std::upper_bound(first, first + n, tt) - first) - 1;
      w = (tt - t_(j)) / (t_(j + 1) - t_(j));
    }
    for (std::size_t i = 0; i < index_.size(); ++i) {
      const auto row = static_cast<Eigen::Index>(i);
      r(index_[i]) = w == 0.0 ? v_(row, j) : (1.0 - w) * v_(row, j) + w * v_(row, j + 1);
    }
  }

 private:
  Eigen::VectorXd base_;
  std::vector<int> index_;
  Eigen::VectorXd t_;  ///< samples, strictly increasing [s]
  Eigen::MatrixXd v_;  ///< driven states x samples
  double shift_;
};

// -----------------------------------------------------------------------------------------
// make_reference helpers
// -----------------------------------------------------------------------------------------

int state_index(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

/// Indices of `states` for a path kind that drives `dim` axes (optionally with velocities).
std::vector<int> path_states(const ReferenceConfig& c, const std::vector<std::string>& names,
                             const std::vector<int>& counts, const char* counts_text) {
  const int got = c.states.empty() ? (c.state.empty() ? 0 : 1) : static_cast<int>(c.states.size());
  if (std::find(counts.begin(), counts.end(), got) == counts.end() || (c.states.empty() && !c.state.empty())) {
    std::string msg = c.kind + " drives " + counts_text + ", got " + std::to_string(got);
    if (c.states.empty() && !c.state.empty())
      msg += " (`state: " + c.state + "`); list them as `states: [...]`";
    else if (got == 0)
      msg += "; list them as `states: [...]` (states: " + join(names) + ")";
    throw InputError("reference.states", msg);
  }
  std::vector<int> idx;
  for (std::size_t i = 0; i < c.states.size(); ++i) {
    const int k = state_index(names, c.states[i]);
    const std::string where = "reference.states[" + std::to_string(i) + "]";
    if (k < 0) throw InputError(where, "unknown state '" + c.states[i] + "'; states: " + join(names));
    if (std::find(idx.begin(), idx.end(), k) != idx.end())
      throw InputError(where, "state '" + c.states[i] + "' is listed twice");
    idx.push_back(k);
  }
  return idx;
}

std::string resolve_path(const std::string& file, const std::string& source_dir) {
  const std::filesystem::path p(file);
  if (p.is_absolute() || source_dir.empty()) return file;
  return (std::filesystem::path(source_dir) / p).lexically_normal().string();
}

std::unique_ptr<Reference> make_csv_reference(const ReferenceConfig& c, const std::vector<std::string>& names,
                                              const Eigen::VectorXd& base, double shift,
                                              const std::string& source_dir) {
  if (c.file.empty())
    throw InputError("reference.file",
                     "required for kind 'csv': a CSV file, time column first, "
                     "then columns named after states");
  if (!c.state.empty() || !c.states.empty())
    throw InputError(c.states.empty() ? "reference.state" : "reference.states",
                     "kind 'csv' takes its states from the file's column names; remove this key");
  const std::string path = resolve_path(c.file, source_dir);
  Log log;
  try {
    log = read_log_csv(path);
  } catch (const InputError& e) {
    throw InputError("reference.file", e.what());
  }
  auto fail = [&](int line, const std::string& msg) {
    throw InputError("reference.file", path + ":" + std::to_string(line) + ": " + msg);
  };
  if (log.truncated_last_line) {
    const int line = log.lines.empty() ? 2 : log.lines.back() + 1;
    fail(line, "last line is cut off; a reference file must be complete");
  }
  if (log.samples() == 0) fail(1, "no samples: expected rows of time, values after the header");
  std::vector<int> idx;
  for (std::size_t i = 0; i < log.columns.size(); ++i) {
    const int k = state_index(names, log.columns[i]);
    const std::string col = "column " + std::to_string(i + 2) + " '" + log.columns[i] + "'";
    if (k < 0) fail(1, col + " is not a state; columns after time must be named after states: " + join(names));
    idx.push_back(k);
  }
  for (int j = 0; j < log.samples(); ++j)
    for (Eigen::Index i = 0; i < log.data.rows(); ++i)
      if (!std::isfinite(log.data(i, j)))
        fail(log.lines[static_cast<std::size_t>(j)],
             "column " + std::to_string(i + 2) + " '" + log.columns[static_cast<std::size_t>(i)] +
                 "': missing value (empty or NaN); a reference needs every value");
  return std::make_unique<TableReference>(base, std::move(idx), log.t, log.data, shift);
}

/// The `base` values (zeros when empty): nx finite entries.
Eigen::VectorXd reference_base(const ReferenceConfig& c, const std::vector<std::string>& state_names) {
  const int nx = static_cast<int>(state_names.size());
  Eigen::VectorXd base = Eigen::VectorXd::Zero(nx);
  if (c.base.empty()) return base;
  if (static_cast<int>(c.base.size()) != nx)
    throw InputError("reference.base", "expected " + std::to_string(nx) + " entries (one per state: " +
                                           join(state_names) + "), got " + std::to_string(c.base.size()));
  for (int i = 0; i < nx; ++i) {
    if (!std::isfinite(c.base[i])) throw InputError("reference.base[" + std::to_string(i) + "]", "must be finite");
    base(i) = c.base[i];
  }
  return base;
}

/// Every parameter given is one of the kind's and finite, every required one is given, and only
/// kind csv names a file.
void check_params(const ReferenceConfig& c, const ReferenceKindInfo& spec) {
  const std::vector<std::string> names = spec.param_names();
  for (const auto& [key, value] : c.params) {
    if (std::find(names.begin(), names.end(), key) == names.end())
      throw InputError("reference." + key,
                       "not a parameter of kind '" + c.kind + "'" +
                           (names.empty() ? std::string(" (it takes none)") : "; expected: " + join(names)));
    if (!std::isfinite(value)) throw InputError("reference." + key, "must be finite");
  }
  for (const auto& p : spec.params)
    if (p.required && !c.params.count(p.name))
      throw InputError("reference." + p.name, "required for kind '" + c.kind + "' (" + p.description + ")");
  if (!c.file.empty() && c.kind != "csv")
    throw InputError("reference.file", "only kind 'csv' reads a file (kind is '" + c.kind + "')");
}

/// A reference's parameters, read with defaults.
class Params {
 public:
  explicit Params(const ReferenceConfig& c) : c_(c) {}
  bool has(const std::string& k) const { return c_.params.count(k) > 0; }
  double get(const std::string& k, double def) const {
    auto it = c_.params.find(k);
    return it == c_.params.end() ? def : it->second;
  }
  /// get(k, def), which must be > 0 (else InputError("reference.<k>")).
  double positive(const std::string& k, double def) const {
    const double v = get(k, def);
    if (!(v > 0)) throw InputError("reference." + k, "must be > 0, got " + number(v));
    return v;
  }

 private:
  const ReferenceConfig& c_;
};

/// Base value of a path's axis (0 for an axis the path's states do not cover).
double base_of_axis(const Eigen::VectorXd& base, const std::vector<int>& idx, std::size_t axis) {
  return axis < idx.size() ? base(idx[axis]) : 0.0;
}

/// circle or spiral: the rate from period or omega (one of them), centre from the base.
std::unique_ptr<Reference> make_helix_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names,
                                                const Eigen::VectorXd& base, const Params& p) {
  const bool spiral = c.kind == "spiral";
  const std::vector<int> idx =
      spiral ? path_states(c, state_names, {3, 6}, kSpiralStates) : path_states(c, state_names, {2, 4}, kCircleStates);
  const bool has_period = p.has("period"), has_omega = p.has("omega");
  if (has_period == has_omega)
    throw InputError(has_period ? "reference.omega" : "reference.period",
                     has_period ? "give period or omega, not both"
                                : "required for kind '" + c.kind + "': period [s] or omega [rad/s]");
  const double omega = has_omega ? p.get("omega", 0) : 2.0 * kPi / p.positive("period", 0);
  if (omega == 0.0) throw InputError("reference.omega", "must not be 0");
  const Vec3 center = {p.get("center_x", base_of_axis(base, idx, 0)), p.get("center_y", base_of_axis(base, idx, 1)),
                       spiral ? p.get("center_z", base_of_axis(base, idx, 2)) : 0.0};
  return std::make_unique<HelixReference>(base, idx, spiral ? 3 : 2, p.positive("radius", 0), omega, p.get("phase", 0),
                                          p.get("time", 0), center, spiral ? p.get("climb_rate", 0) : 0.0);
}

/// out_and_back in 1 or 2 axes (`axes`, from the number of states by default).
std::unique_ptr<Reference> make_out_and_back_reference(const ReferenceConfig& c,
                                                       const std::vector<std::string>& state_names,
                                                       const Eigen::VectorXd& base, const Params& p) {
  const std::vector<int> idx = path_states(c, state_names, {1, 2, 4}, kOutAndBackStates);
  const double axes = p.get("axes", idx.size() == 1 ? 1 : 2);
  if (axes != 1 && axes != 2) throw InputError("reference.axes", "must be 1 or 2, got " + number(axes));
  if (idx.size() == 1 && axes != 1)
    throw InputError("reference.axes", "1 state drives 1 axis; axes: 2 needs states [x, y] or [x, y, vx, vy]");
  if (idx.size() == 4 && axes != 2)
    throw InputError("reference.axes", "4 states are (x, y, vx, vy): 2 axes; axes: 1 takes (x) or (x, vx)");
  const int dim = static_cast<int>(axes);
  if (dim == 1 && (p.has("start_y") || p.has("heading")))
    throw InputError(p.has("heading") ? "reference.heading" : "reference.start_y",
                     "only for 2 axes (states [x, y] or [x, y, vx, vy])");
  const double distance = p.get("distance", 0);
  if (distance == 0.0) throw InputError("reference.distance", "must not be 0");
  const double dwell = p.get("dwell", 0);
  if (dwell < 0) throw InputError("reference.dwell", "must be >= 0, got " + number(dwell));
  const double heading = p.get("heading", 0);
  const Vec3 start = {p.get("start_x", base_of_axis(base, idx, 0)),
                      dim == 2 ? p.get("start_y", base_of_axis(base, idx, 1)) : 0.0, 0.0};
  const Vec3 dir = dim == 2 ? Vec3{std::cos(heading), std::sin(heading), 0.0} : Vec3{1.0, 0.0, 0.0};
  return std::make_unique<OutAndBackReference>(base, idx, dim, distance, p.positive("speed", 0), dwell,
                                               p.get("time", 0), start, dir);
}

/// racetrack: width <= length.
std::unique_ptr<Reference> make_racetrack_reference(const ReferenceConfig& c,
                                                    const std::vector<std::string>& state_names,
                                                    const Eigen::VectorXd& base, const Params& p) {
  const std::vector<int> idx = path_states(c, state_names, {2, 4}, kRacetrackStates);
  const double length = p.positive("length", 6), width = p.positive("width", 3);
  if (width > length)
    throw InputError("reference.width", "must be <= length (" + number(length) + "), got " + number(width));
  return std::make_unique<RacetrackReference>(base, idx, length, width, p.positive("speed", 0), p.positive("laps", 1),
                                              p.get("time", 0), p.get("start_x", base_of_axis(base, idx, 0)),
                                              p.get("start_y", base_of_axis(base, idx, 1)));
}

/// The state a scalar kind drives (`state`, or `states` with one entry): its index, or −1 for
/// kind constant without one.
int scalar_state(const ReferenceConfig& c, const std::vector<std::string>& state_names) {
  if (!c.states.empty()) {
    if (c.states.size() != 1 || !c.state.empty())
      throw InputError("reference.states", "kind '" + c.kind + "' drives one state: write `state: <name>`, got " +
                                               std::to_string(c.states.size()) + " states");
  }
  const std::string& one = c.states.empty() ? c.state : c.states.front();
  const std::string key = c.states.empty() ? "reference.state" : "reference.states[0]";
  int index = -1;
  if (!one.empty()) {
    index = state_index(state_names, one);
    if (index < 0) throw InputError(key, "unknown state '" + one + "'; states: " + join(state_names));
  } else if (c.kind != "constant") {
    throw InputError("reference.state", "required for kind '" + c.kind + "'; states: " + join(state_names));
  }
  return index;
}

/// constant, sine, step, ramp, square, sawtooth: one state driven, offsets default to its base.
std::unique_ptr<Reference> make_scalar_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names,
                                                 const Eigen::VectorXd& base, const Params& p) {
  const int index = scalar_state(c, state_names);
  if (c.kind == "sine")
    return std::make_unique<SineReference>(base, index, p.get("amplitude", 0), p.get("omega", 0), p.get("phase", 0),
                                           p.get("offset", index >= 0 ? base(index) : 0.0));
  if (c.kind == "step")
    return std::make_unique<StepReference>(base, index, p.get("size", 0), p.get("time", 0),
                                           p.get("initial", index >= 0 ? base(index) : 0.0));
  const double here = index >= 0 ? base(index) : 0.0;
  if (c.kind == "ramp") {
    const double slope = p.get("slope", 0);
    const double inf = std::numeric_limits<double>::infinity();
    return std::make_unique<RampReference>(base, index, slope, p.get("time", 0), p.get("initial", here),
                                           p.get("final", slope >= 0 ? inf : -inf));
  }
  if (c.kind == "square" || c.kind == "sawtooth") {
    const double period = p.get("period", 0);
    if (!(period > 0)) throw InputError("reference.period", "must be > 0");
    if (c.kind == "square")
      return std::make_unique<SquareReference>(base, index, p.get("amplitude", 0), period, p.get("offset", here),
                                               p.get("time", 0));
    return std::make_unique<SawtoothReference>(base, index, p.get("amplitude", 0), period, p.get("offset", here),
                                               p.get("time", 0));
  }
  return std::make_unique<ConstantReference>(base, -1);
}

}  // namespace

std::vector<std::string> ReferenceKindInfo::param_names() const {
  std::vector<std::string> out;
  for (const auto& p : params) out.push_back(p.name);
  return out;
}

const std::vector<ReferenceKindInfo>& reference_kind_info() {
  static const std::vector<ReferenceKindInfo> info = build_kind_info();
  return info;
}

std::vector<std::string> reference_kinds() {
  std::vector<std::string> out;
  for (const auto& k : reference_kind_info()) out.push_back(k.kind);
  return out;
}

std::unique_ptr<Reference> make_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names,
                                          const std::vector<std::string>& input_names,
                                          const Eigen::VectorXd& operating_input, const std::string& source_dir) {
  return with_input_reference(make_state_reference(c, state_names, source_dir), c, input_names, operating_input,
                              source_dir);
}

std::unique_ptr<Reference> make_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names, int nu,
                                          const std::string& source_dir) {
  std::vector<std::string> inputs;
  for (int i = 0; i < nu; ++i) {
    std::string name = "u";  // (not "u" + ...: GCC 12 reports a false -Wrestrict there)
    name += std::to_string(i);
    inputs.push_back(name);
  }
  return make_reference(c, state_names, inputs, Eigen::VectorXd::Zero(nu), source_dir);
}

std::unique_ptr<Reference> make_state_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names,
                                                const std::string& source_dir) {
  const ReferenceKindInfo* spec = find_kind(c.kind);
  if (!spec) throw InputError("reference.kind", "unknown kind '" + c.kind + "'; known: " + join(reference_kinds()));
  const Eigen::VectorXd base = reference_base(c, state_names);
  check_params(c, *spec);
  const Params params(c);
  if (c.kind == "csv") return make_csv_reference(c, state_names, base, params.get("time", 0), source_dir);
  if (c.kind == "circle" || c.kind == "spiral") return make_helix_reference(c, state_names, base, params);
  if (c.kind == "out_and_back") return make_out_and_back_reference(c, state_names, base, params);
  if (c.kind == "racetrack") return make_racetrack_reference(c, state_names, base, params);
  return make_scalar_reference(c, state_names, base, params);
}

void sample_window(const Reference& ref, double t, double dt, Eigen::Ref<Eigen::MatrixXd> x_ref,
                   Eigen::Ref<Eigen::MatrixXd> u_ref) {
  for (Eigen::Index k = 0; k < x_ref.cols(); ++k) ref.state(t + static_cast<double>(k) * dt, x_ref.col(k));
  for (Eigen::Index k = 0; k < u_ref.cols(); ++k) ref.input(t + static_cast<double>(k) * dt, u_ref.col(k));
}

}  // namespace mpc
