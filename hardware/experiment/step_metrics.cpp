#include "hardware/experiment/step_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flexlab {

namespace {

// First time after index i0 at which s(t) crosses level (from below), interpolated.
double first_crossing(const Eigen::VectorXd& t, const Eigen::VectorXd& s, Eigen::Index i0, double level) {
  for (Eigen::Index i = std::max<Eigen::Index>(i0, 1); i < t.size(); ++i) {
    if (s[i - 1] < level && s[i] >= level) {
      const double a = (level - s[i - 1]) / (s[i] - s[i - 1]);
      return t[i - 1] + a * (t[i] - t[i - 1]);
    }
    if (i == i0 && s[i] >= level) return t[i];
  }
  return -1;
}

Eigen::Index first_index_at(const Eigen::VectorXd& t, double t0) {
  Eigen::Index i = 0;
  while (i < t.size() && t[i] < t0 - 1e-12) ++i;
  return i;
}

}  // namespace

StepMetrics step_metrics(const Eigen::VectorXd& t, const Eigen::VectorXd& y, double t_step,
                         double y0, double y1, double tolerance) {
  if (t.size() != y.size() || t.size() < 2) throw std::invalid_argument("step_metrics: t and y must have equal sizes ≥ 2");
  const double d = y1 - y0;
  if (d == 0) throw std::invalid_argument("step_metrics: the step has zero size");
  StepMetrics m;
  const Eigen::Index i0 = first_index_at(t, t_step);
  if (i0 >= t.size()) return m;
  const Eigen::VectorXd s = (y.array() - y0) / d;  // normalised: 0 → 1
  const double t10 = first_crossing(t, s, i0, 0.1), t90 = first_crossing(t, s, i0, 0.9);
  if (t10 >= 0 && t90 >= 0) m.rise_time = t90 - t10;
  double worst = 0;
  Eigen::Index last_out = -1;
  for (Eigen::Index i = i0; i < t.size(); ++i) {
    worst = std::max(worst, s[i] - 1.0);
    if (std::abs(s[i] - 1.0) > tolerance) last_out = i;
  }
  m.overshoot_percent = 100 * worst;
  if (last_out < 0) {
    m.settling_time = 0;
  } else if (last_out + 1 < t.size()) {
    m.settling_time = t[last_out + 1] - t_step;
  }
  m.final_error = y[y.size() - 1] - y1;
  return m;
}

DecayMetrics decay_metrics(const Eigen::VectorXd& t, const Eigen::VectorXd& v, double t_step,
                           double fraction) {
  if (t.size() != v.size() || t.size() < 2) throw std::invalid_argument("decay_metrics: t and v must have equal sizes ≥ 2");
  DecayMetrics m;
  const Eigen::Index i0 = first_index_at(t, t_step);
  if (i0 >= t.size()) return m;
  const double end = v[v.size() - 1];
  for (Eigen::Index i = i0; i < t.size(); ++i) m.peak = std::max(m.peak, std::abs(v[i] - end));
  Eigen::Index last = -1;
  for (Eigen::Index i = i0; i < t.size(); ++i) {
    if (std::abs(v[i] - end) > fraction * m.peak) last = i;
  }
  m.decay_time = last < 0 ? 0 : (last + 1 < t.size() ? t[last + 1] - t_step : -1);
  const Eigen::Index tail = std::max<Eigen::Index>(1, t.size() / 5);
  const auto late = v.tail(tail);
  m.late_amplitude = 0.5 * (late.maxCoeff() - late.minCoeff());
  return m;
}

}  // namespace flexlab
