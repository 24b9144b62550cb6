// Step-response figures of a recorded signal, as tabulated in docs/experiments.md.
//
// For a response y(t) to a set-point step from y0 to y1 at t_step (Δ = y1 − y0):
//   rise_time      t(90 %) − t(10 %) of Δ, first crossings after t_step [s]
//   settling_time  last time |y − y1| > tolerance·|Δ|, measured from t_step [s]
//                  (−1 if it is still outside at the end of the record)
//   overshoot      100 · max(0, max over t ≥ t_step of (y − y1)/Δ) [%]
//   final_error    y(end) − y1 (the signal's units)
// Crossing times are linearly interpolated between samples. For a vibration signal
// v(t) the decay figures are: peak = max |v − v_end| after t_step and decay_time, the
// last time |v − v_end| exceeds fraction·peak, from t_step [s], and late_amplitude =
// half the peak-to-peak range of v over the record's last fifth (what vibration remains).
#pragma once

#include <Eigen/Dense>

namespace flexlab {

struct StepMetrics {
  double rise_time = -1, settling_time = -1, overshoot_percent = 0, final_error = 0;
};

StepMetrics step_metrics(const Eigen::VectorXd& t, const Eigen::VectorXd& y, double t_step,
                         double y0, double y1, double tolerance = 0.02);

struct DecayMetrics {
  double peak = 0, decay_time = -1, late_amplitude = 0;
};

DecayMetrics decay_metrics(const Eigen::VectorXd& t, const Eigen::VectorXd& v, double t_step,
                           double fraction = 0.05);

}  // namespace flexlab
