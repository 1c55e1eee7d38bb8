// Measurement gating: non-finite, range, rate and Mahalanobis chi-square checks, with counts.
#include <cmath>
#include <limits>

#include "mpc/common/error.hpp"
#include "mpc/estimation/estimator.hpp"

namespace mpc {

namespace {

std::string size_msg(const char* field, int expected, Eigen::Index got) {
  return std::string("gate.") + field + ": expected " + std::to_string(expected) + " entries, got " +
         std::to_string(got);
}

}  // namespace

// P(a, x) by its power series for x < a + 1 and by the continued fraction of Q = 1 − P
// (modified Lentz) otherwise; both converge fast in their region.
double regularized_gamma_p(double a, double x) {
  if (!(a > 0.0) || std::isnan(x)) return std::numeric_limits<double>::quiet_NaN();
  if (x <= 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // γ(a, x) / Γ(a) = e^{−x} x^a / Γ(a+1) Σ_n x^n / ((a+1)…(a+n)).
    double term = 1.0 / a, sum = term, ap = a;
    for (int n = 0; n < 1000; ++n) {
      ap += 1.0;
      term *= x / ap;
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-16) break;
    }
    return std::min(1.0, sum * std::exp(log_prefactor));
  }
  // Q(a, x) = e^{−x} x^a / Γ(a) · 1 / (x + 1 − a − 1·(1−a) / (x + 3 − a − …)).
  constexpr double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_prefactor) * h);
}

double chi2_quantile(int dof, double p) {
  if (dof < 1) throw InputError("gate.chi2", "degrees of freedom must be >= 1, got " + std::to_string(dof));
  if (!(p > 0.0 && p < 1.0)) throw InputError("gate.chi2_probability", "must be in (0, 1), got " + std::to_string(p));
  const double a = 0.5 * dof;
  double lo = 0.0, hi = std::max(10.0, 2.0 * dof);
  while (regularized_gamma_p(a, 0.5 * hi) < p) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (regularized_gamma_p(a, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

const char* to_string(GateVerdict v) {
  switch (v) {
    case GateVerdict::accepted:
      return "accepted";
    case GateVerdict::non_finite:
      return "non_finite";
    case GateVerdict::out_of_range:
      return "out_of_range";
    case GateVerdict::too_fast:
      return "too_fast";
    case GateVerdict::innovation:
      return "innovation";
  }
  return "unknown";
}

std::vector<std::string> GateSettings::validate(int ny) const {
  std::vector<std::string> out;
  if (y_min.size() != 0 && y_min.size() != ny) out.push_back(size_msg("y_min", ny, y_min.size()));
  if (y_max.size() != 0 && y_max.size() != ny) out.push_back(size_msg("y_max", ny, y_max.size()));
  if ((y_min.size() == 0) != (y_max.size() == 0)) out.push_back("gate.y_max: y_min and y_max must be given together");
  if (y_min.size() == ny && y_max.size() == ny) {
    for (int i = 0; i < ny; ++i)
      if (std::isnan(y_min(i)) || std::isnan(y_max(i)) || y_min(i) > y_max(i))
        out.push_back("gate.y_min: entry " + std::to_string(i) + " must be <= y_max, got " + std::to_string(y_min(i)) +
                      " > " + std::to_string(y_max(i)));
  }
  if (max_rate.size() != 0) {
    if (max_rate.size() != ny) out.push_back(size_msg("max_rate", ny, max_rate.size()));
    for (int i = 0; i < max_rate.size(); ++i)
      if (!(max_rate(i) > 0.0))
        out.push_back("gate.max_rate: entry " + std::to_string(i) + " must be > 0, got " + std::to_string(max_rate(i)));
    if (!(dt > 0.0) || !std::isfinite(dt))
      out.push_back("gate.dt: must be > 0 with max_rate, got " + std::to_string(dt));
  }
  if (chi2_probability != 0.0 && !(chi2_probability > 0.0 && chi2_probability < 1.0))
    out.push_back("gate.chi2_probability: must be 0 (off) or in (0, 1), got " + std::to_string(chi2_probability));
  return out;
}

MeasurementGate::MeasurementGate(const GateSettings& settings, int ny) : s_(settings) {
  const auto problems = s_.validate(ny);
  if (!problems.empty()) {
    const auto& first = problems.front();
    const auto colon = first.find(": ");
    throw InputError(first.substr(0, colon), first.substr(colon + 2));
  }
  if (s_.chi2_probability > 0.0) threshold_ = chi2_quantile(ny, s_.chi2_probability);
  y_last_ = Eigen::VectorXd::Zero(ny);
}

void MeasurementGate::reset() {
  counts_ = {};
  have_last_ = false;
  since_last_ = 0;
}

GateVerdict MeasurementGate::screen(const Eigen::Ref<const Eigen::VectorXd>& y) {
  ++since_last_;
  for (Eigen::Index i = 0; i < y.size(); ++i)
    if (!std::isfinite(y(i))) return GateVerdict::non_finite;
  if (s_.y_min.size() == y.size()) {
    for (Eigen::Index i = 0; i < y.size(); ++i)
      if (y(i) < s_.y_min(i) || y(i) > s_.y_max(i)) return GateVerdict::out_of_range;
  }
  if (have_last_ && s_.max_rate.size() == y.size()) {
    const double elapsed = s_.dt * since_last_;
    for (Eigen::Index i = 0; i < y.size(); ++i)
      if (std::abs(y(i) - y_last_(i)) > s_.max_rate(i) * elapsed) return GateVerdict::too_fast;
  }
  return GateVerdict::accepted;
}

GateVerdict MeasurementGate::screen_innovation(double d2) const {
  if (threshold_ > 0.0 && !(d2 <= threshold_)) return GateVerdict::innovation;
  return GateVerdict::accepted;
}

void MeasurementGate::record(GateVerdict v, const Eigen::Ref<const Eigen::VectorXd>& y) {
  switch (v) {
    case GateVerdict::accepted:
      if (y_last_.size() == y.size()) {
        y_last_ = y;
        have_last_ = true;
      }
      since_last_ = 0;
      break;
    case GateVerdict::non_finite:
      ++counts_.non_finite;
      break;
    case GateVerdict::out_of_range:
      ++counts_.out_of_range;
      break;
    case GateVerdict::too_fast:
      ++counts_.too_fast;
      break;
    case GateVerdict::innovation:
      ++counts_.innovation;
      break;
  }
}

}  // namespace mpc
