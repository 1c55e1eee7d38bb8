#include "mpc/model/integrator.hpp"

#include <algorithm>
#include <cmath>

namespace mpc {

Rk4::Rk4(int n) : k1_(n), k2_(n), k3_(n), k4_(n), tmp_(n) {}

void Rk4::integrate(const OdeRhs& f, double t0, double t1, Eigen::Ref<Eigen::VectorXd> x, int steps) {
  integrate_steps(f, t0, (t1 - t0) / steps, steps, x);
}

void Rk4::integrate_steps(const OdeRhs& f, double t0, double h, int steps, Eigen::Ref<Eigen::VectorXd> x) {
  for (int s = 0; s < steps; ++s) {
    const double t = t0 + s * h;
    f(t, x, k1_);
    tmp_ = x + 0.5 * h * k1_;
    f(t + 0.5 * h, tmp_, k2_);
    tmp_ = x + 0.5 * h * k2_;
    f(t + 0.5 * h, tmp_, k3_);
    tmp_ = x + h * k3_;
    f(t + h, tmp_, k4_);
    x += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }
}

namespace {
// Dormand–Prince 5(4) tableau.
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176, a65 = -5103.0 / 18656;
// 5th-order weights (also row 7, FSAL).
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
// Difference between the 5th- and 4th-order weights.
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200, e6 = 22.0 / 525,
                 e7 = -1.0 / 40;
}  // namespace

Rk45::Rk45(int n, const Rk45Settings& s) : s_(s), y_(n), y5_(n), err_(n) {
  for (auto& k : k_) k.resize(n);
}

const Rk45Stats& Rk45::integrate(const OdeRhs& f, double t0, double t1, Eigen::Ref<Eigen::VectorXd> x) {
  stats_ = Rk45Stats{};
  const double span = t1 - t0;
  if (span <= 0) return stats_;
  const double h_max = s_.h_max > 0 ? std::min(s_.h_max, span) : span;
  double h = h_ > 0 ? std::min(h_, h_max) : std::min(h_max, 0.01 * span + 1e-3 * h_max);
  double t = t0;
  f(t, x, k_[0]);
  while (t < t1) {
    if (stats_.accepted + stats_.rejected >= s_.max_steps) {
      stats_.ok = false;
      break;
    }
    bool last = false;
    if (t + h >= t1 - 1e-14 * std::abs(t1)) {
      h = t1 - t;
      last = true;
    }
    y_ = x + h * a21 * k_[0];
    f(t + c2 * h, y_, k_[1]);
    y_ = x + h * (a31 * k_[0] + a32 * k_[1]);
    f(t + c3 * h, y_, k_[2]);
    y_ = x + h * (a41 * k_[0] + a42 * k_[1] + a43 * k_[2]);
    f(t + c4 * h, y_, k_[3]);
    y_ = x + h * (a51 * k_[0] + a52 * k_[1] + a53 * k_[2] + a54 * k_[3]);
    f(t + c5 * h, y_, k_[4]);
    y_ = x + h * (a61 * k_[0] + a62 * k_[1] + a63 * k_[2] + a64 * k_[3] + a65 * k_[4]);
    f(t + h, y_, k_[5]);
    y5_ = x + h * (b1 * k_[0] + b3 * k_[2] + b4 * k_[3] + b5 * k_[4] + b6 * k_[5]);
    f(t + h, y5_, k_[6]);
    err_ = h * (e1 * k_[0] + e3 * k_[2] + e4 * k_[3] + e5 * k_[4] + e6 * k_[5] + e7 * k_[6]);
    double sum = 0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double sc = s_.atol + s_.rtol * std::max(std::abs(x(i)), std::abs(y5_(i)));
      sum += (err_(i) / sc) * (err_(i) / sc);
    }
    const double err = std::sqrt(sum / static_cast<double>(std::max<Eigen::Index>(1, x.size())));
    const double factor = err == 0 ? 5.0 : std::clamp(0.9 * std::pow(err, -0.2), 0.2, 5.0);
    if (err <= 1.0 && std::isfinite(err)) {
      t = last ? t1 : t + h;
      x = y5_;
      k_[0].swap(k_[6]);  // first-same-as-last
      ++stats_.accepted;
      h_ = std::min(h * factor, h_max);
      h = h_;
    } else {
      ++stats_.rejected;
      h *= std::isfinite(err) ? std::max(factor, 0.2) : 0.2;
      if (h < s_.h_min) {
        stats_.ok = false;
        break;
      }
    }
  }
  return stats_;
}

}  // namespace mpc
