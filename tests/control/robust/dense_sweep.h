// Test fixture: ‖G‖∞ measured by brute force, independent of SLICOT's AB13DD — σ̄ of the
// transfer matrix (tests/control/lti_fixtures.h tf_at: a dense complex LU) over a dense
// grid, then golden-section refinement in the bracket of each of the 10 highest grid
// maxima. Continuous: ω = 0, `points` log-spaced in [10^lo, 10^hi] and ω → ∞ (σ̄(D));
// discrete: `points` equally spaced θ = ωTs in [0, π]. Every value is a genuine
// evaluation, so the result is a lower bound of the supremum.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

#include "control/state_space.h"
#include "tests/control/lti_fixtures.h"

namespace flexlab::test {

/// σ̄(G) at ω [rad/s]: s = jω, or z = e^{jωTs}.
inline double gain_at(const StateSpace& s, double w) {
  const std::complex<double> z = s.Ts > 0 ? std::polar(1.0, w * s.Ts) : std::complex<double>(0.0, w);
  return Eigen::JacobiSVD<Eigen::MatrixXcd>(tf_at(s, z)).singularValues()(0);
}

struct Sweep {
  double gain = 0, omega = 0;  // the peak and where (+inf: σ̄(D) at ω → ∞)
};

inline Sweep dense_sweep(const StateSpace& s, double lo, double hi, int points) {
  std::vector<double> w;
  if (s.Ts > 0) {
    for (int i = 0; i < points; ++i) w.push_back(std::numbers::pi / s.Ts * double(i) / double(points - 1));
  } else {
    w.push_back(0.0);
    for (int i = 0; i < points; ++i) w.push_back(std::pow(10.0, lo + (hi - lo) * double(i) / double(points - 1)));
  }
  std::vector<double> g(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) g[i] = gain_at(s, w[i]);
  Sweep best;
  std::vector<std::size_t> maxima;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (g[i] > best.gain) best = {g[i], w[i]};
    const bool left = i == 0 || g[i] >= g[i - 1], right = i + 1 == w.size() || g[i] >= g[i + 1];
    if (left && right) maxima.push_back(i);
  }
  std::sort(maxima.begin(), maxima.end(), [&](std::size_t a, std::size_t b) { return g[a] > g[b]; });
  if (maxima.size() > 10) maxima.resize(10);
  const bool logscale = !(s.Ts > 0);
  for (std::size_t i : maxima) {
    double a = w[i > 0 ? i - 1 : i], b = w[i + 1 < w.size() ? i + 1 : i];
    if (logscale && a == 0) a = w[i] / 2;  // the bracket of ω = 0 (or the first point)
    if (logscale) a = std::log(a), b = std::log(b);
    auto f = [&](double x) {
      const double om = logscale ? std::exp(x) : x;
      const double v = gain_at(s, om);
      if (v > best.gain) best = {v, om};
      return v;
    };
    const double r = (std::sqrt(5.0) - 1) / 2;
    double x1 = b - r * (b - a), x2 = a + r * (b - a), f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < 80; ++it) {
      if (f1 < f2) {
        a = x1, x1 = x2, f1 = f2, x2 = a + r * (b - a), f2 = f(x2);
      } else {
        b = x2, x2 = x1, f2 = f1, x1 = b - r * (b - a), f1 = f(x1);
      }
    }
  }
  if (!(s.Ts > 0) && s.D.size() > 0) {
    const double dinf = Eigen::JacobiSVD<Eigen::MatrixXd>(s.D).singularValues()(0);
    if (dinf > best.gain) best = {dinf, std::numeric_limits<double>::infinity()};
  }
  return best;
}

}  // namespace flexlab::test
