// ForceEstimator: the tangential tip force of a one-joint flexible arm estimated from
// its joint motion (thesis §6.1, eqs. 6-3 … 6-6), gravity compensated.
//
// The rigid counterpart about the motor axis, with a tangential tip force f_t at
// radius L1 (the tip's distance from the axis):
//   J q̈ = τ_m + τ_g(q) + L1 f_t
// Eq. 6-6 with q̈_rigid = (τ_m + τ_g(q))/J:
//   f̂_raw = (q̈_meas − q̈_rigid)·J/L1 = (J q̈_meas − τ_m − τ_g(q)) / L1
// τ_g(q) is the gravity torque of the rigid mechanism at q (given by the caller; the
// thesis's eq. 6-3 has none, so its estimate is biased by the weight anywhere but at
// the vertical). A force with other components reports its tangential part (the
// torque it makes about the axis, divided by L1).
// τ_m is the torque applied over the period that ends at the sample (the rig's
// applied torque: what acts at the sampling instant). q̈_meas, by the chosen source:
//   accelerometer  a joint accelerometer's reading for the period that ends now (its
//                  mean over the period, as hardware/sim_rig.h models it), paired
//                  with τ_m of that period and τ_g(q_k);
//   encoder        the second difference of the angle, (q_k − 2q_{k−1} + q_{k−2})/Ts²:
//                  exactly the mean of the accelerations of the two periods when each
//                  is constant, so it is paired with the mean of those periods' torques
//                  and τ_g(q_{k−1}) — the force about t_{k−1}, one period late.
// f̂ = LP(f̂_raw), a 2nd-order low-pass (control/low_pass.h), ω_c = 20 rad/s, ζ = 1/√2
// by default: the raw estimate carries the arm's vibration, which eq. 6-5 neglects.
// Units: q rad, q̈ rad/s², τ N·m, J kg·m², L1 m, Ts s, ω_c rad/s, f N.
#pragma once

#include <numbers>

#include "control/low_pass.h"

namespace flexlab {

enum class AccelerationSource { accelerometer, encoder };

struct ForceEstimatorParams {
  double J = 0;                         // rigid inertia about the motor axis [kg·m²]
  double L1 = 0;                        // moment arm of the tip force [m]
  double Ts = 0;                        // sample period [s]
  double cutoff = 20.0;                 // low-pass ω_c [rad/s]
  double damping = std::numbers::sqrt2 / 2;  // low-pass ζ
  AccelerationSource source = AccelerationSource::encoder;
};

class ForceEstimator {
 public:
  /// std::invalid_argument naming the field ("J", "L1", "Ts", "cutoff", "damping").
  explicit ForceEstimator(const ForceEstimatorParams& p);

  /// One sample: encoder angle q [rad], accelerometer reading qdd [rad/s²] (ignored
  /// with the encoder source), the motor torque τ_m applied over the period that ends
  /// now [N·m] and the gravity torque τ_g(q) [N·m]. Returns the filtered estimate [N];
  /// 0 until the encoder source has three angles.
  double update(double q, double qdd, double tau, double tau_g);
  /// The unfiltered estimate of the last update [N].
  double raw() const { return raw_; }
  /// The filtered estimate of the last update [N].
  double estimate() const { return filter_.output(); }
  /// Forgets the history: no force, at rest.
  void reset();

 private:
  ForceEstimatorParams p_;
  SecondOrderLowPass filter_;
  double q1_ = 0, q2_ = 0;        // q_{k−1}, q_{k−2}
  double tau1_ = 0, tau_g1_ = 0;  // τ_m of the previous period, τ_g(q_{k−1})
  int samples_ = 0;
  double raw_ = 0;
};

}  // namespace flexlab
