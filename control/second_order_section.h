// SecondOrderSection: one discrete second-order filter section (a "biquad"),
//   H(s) = (β₂ s² + β₁ s + β₀) / (s² + α₁ s + α₀),
// sampled at Ts by the bilinear (Tustin) map prewarped at a frequency ω_p,
//   s = K (z − 1)/(z + 1),  K = ω_p / tan(ω_p Ts / 2),
// so the discrete section's response at ω_p equals H(jω_p) exactly. Direct form II
// transposed, one sample in, one out, no allocation.
// The sections a loop shaper uses (prewarped at their own ω):
//   low_pass(ω, ζ)         H = ω² / (s² + 2ζω s + ω²)                 (|H(jω)| = 1/(2ζ))
//   notch(ω, ζ, depth)     H = (s² + 2ζ·depth·ω s + ω²) / (s² + 2ζω s + ω²)
//                          (|H(jω)| = depth, unit gain at DC and at high frequency;
//                           ζ sets the width: −3 dB points near ω(1 ± ζ) for a deep notch)
// Stable for every ω < π/Ts (the prewarp needs ω below Nyquist) and α₁, α₀ > 0.
// Units: ω in rad/s, Ts in s; the signal's own units.
#pragma once

#include "control/state_space.h"

namespace flexlab {

class SecondOrderSection {
 public:
  SecondOrderSection() = default;  // the identity
  /// Continuous (β₂, β₁, β₀; α₁, α₀) at Ts [s], prewarped at prewarp [rad/s] below π/Ts.
  /// std::invalid_argument naming "Ts", "prewarp" or "coefficients" (not finite) otherwise.
  static SecondOrderSection tustin(double b2, double b1, double b0, double a1, double a0, double Ts, double prewarp);
  /// ω > 0 below π/Ts, ζ > 0; throws naming "cutoff"/"omega", "damping"/"zeta", "depth".
  static SecondOrderSection low_pass(double cutoff, double damping, double Ts);
  /// depth in [0, 1].
  static SecondOrderSection notch(double omega, double zeta, double depth, double Ts);

  /// Filters one sample.
  double step(double x);
  /// Sets the state to the steady state of a constant input x (output: DC gain · x).
  void reset(double x = 0.0);
  double output() const { return y_; }
  /// The section as a discrete state-space system (states s1, s2 of the direct form).
  StateSpace state_space(double Ts) const;

 private:
  double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;  // y_k = b·x − a·y (a0 = 1)
  double s1_ = 0, s2_ = 0, y_ = 0;                      // transposed direct form II state
};

}  // namespace flexlab
