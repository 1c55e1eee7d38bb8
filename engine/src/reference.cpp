#include "mpc/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "mpc/error.hpp"

namespace mpc {
namespace {

struct KindSpec {
  const char* kind;
  std::vector<std::string> required;
  std::vector<std::string> optional;
};

const std::vector<KindSpec>& specs() {
  static const std::vector<KindSpec> s = {
      {"constant", {}, {}},
      {"sine", {"amplitude", "omega"}, {"phase", "offset"}},
      {"step", {"size"}, {"time", "initial"}},
      {"ramp", {"slope"}, {"time", "initial", "final"}},
      {"square", {"amplitude", "period"}, {"offset", "time"}},
      {"sawtooth", {"amplitude", "period"}, {"offset", "time"}},
  };
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// One state driven by a scalar signal; all others held at base.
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

}  // namespace

std::vector<std::string> reference_kinds() {
  std::vector<std::string> out;
  for (const auto& s : specs()) out.push_back(s.kind);
  return out;
}

std::unique_ptr<Reference> make_reference(const ReferenceConfig& c, const std::vector<std::string>& state_names,
                                          int nu) {
  (void)nu;
  const KindSpec* spec = nullptr;
  for (const auto& s : specs())
    if (c.kind == s.kind) spec = &s;
  if (!spec) throw InputError("reference.kind", "unknown kind '" + c.kind + "'; known: " + join(reference_kinds()));

  const int nx = static_cast<int>(state_names.size());
  Eigen::VectorXd base = Eigen::VectorXd::Zero(nx);
  if (!c.base.empty()) {
    if (static_cast<int>(c.base.size()) != nx)
      throw InputError("reference.base", "expected " + std::to_string(nx) + " entries (one per state: " +
                                             join(state_names) + "), got " + std::to_string(c.base.size()));
    for (int i = 0; i < nx; ++i) {
      if (!std::isfinite(c.base[i])) throw InputError("reference.base[" + std::to_string(i) + "]", "must be finite");
      base(i) = c.base[i];
    }
  }

  std::set<std::string> allowed(spec->required.begin(), spec->required.end());
  allowed.insert(spec->optional.begin(), spec->optional.end());
  for (const auto& [key, value] : c.params) {
    if (!allowed.count(key))
      throw InputError("reference." + key, "not a parameter of kind '" + c.kind + "'" +
                                               (allowed.empty() ? std::string(" (it takes none)")
                                                                : "; expected: " + join({allowed.begin(), allowed.end()})));
    if (!std::isfinite(value)) throw InputError("reference." + key, "must be finite");
  }
  for (const auto& key : spec->required)
    if (!c.params.count(key)) throw InputError("reference." + key, "required for kind '" + c.kind + "'");
  auto get = [&](const std::string& k, double def) {
    auto it = c.params.find(k);
    return it == c.params.end() ? def : it->second;
  };

  int index = -1;
  if (!c.state.empty()) {
    for (int i = 0; i < nx; ++i)
      if (state_names[i] == c.state) index = i;
    if (index < 0) throw InputError("reference.state", "unknown state '" + c.state + "'; states: " + join(state_names));
  } else if (c.kind != "constant") {
    throw InputError("reference.state", "required for kind '" + c.kind + "'; states: " + join(state_names));
  }

  if (c.kind == "sine")
    return std::make_unique<SineReference>(base, index, get("amplitude", 0), get("omega", 0), get("phase", 0),
                                           get("offset", index >= 0 ? base(index) : 0.0));
  if (c.kind == "step")
    return std::make_unique<StepReference>(base, index, get("size", 0), get("time", 0),
                                           get("initial", index >= 0 ? base(index) : 0.0));
  const double here = index >= 0 ? base(index) : 0.0;
  if (c.kind == "ramp") {
    const double slope = get("slope", 0);
    const double inf = std::numeric_limits<double>::infinity();
    return std::make_unique<RampReference>(base, index, slope, get("time", 0), get("initial", here),
                                           get("final", slope >= 0 ? inf : -inf));
  }
  if (c.kind == "square" || c.kind == "sawtooth") {
    const double period = get("period", 0);
    if (!(period > 0)) throw InputError("reference.period", "must be > 0");
    if (c.kind == "square")
      return std::make_unique<SquareReference>(base, index, get("amplitude", 0), period, get("offset", here),
                                               get("time", 0));
    return std::make_unique<SawtoothReference>(base, index, get("amplitude", 0), period, get("offset", here),
                                               get("time", 0));
  }
  return std::make_unique<ConstantReference>(base, -1);
}

void sample_window(const Reference& ref, double t, double dt, Eigen::Ref<Eigen::MatrixXd> x_ref,
                   Eigen::Ref<Eigen::MatrixXd> u_ref) {
  for (Eigen::Index k = 0; k < x_ref.cols(); ++k) ref.state(t + static_cast<double>(k) * dt, x_ref.col(k));
  for (Eigen::Index k = 0; k < u_ref.cols(); ++k) ref.input(t + static_cast<double>(k) * dt, u_ref.col(k));
}

}  // namespace mpc
