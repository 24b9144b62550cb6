// SecondOrderLowPass: the discrete 2nd-order low-pass
//   H(s) = ω_c² / (s² + 2ζω_c s + ω_c²)
// sampled at Ts by the bilinear (Tustin) map with prewarping at ω_c, so the discrete
// filter's gain at ω_c equals |H(jω_c)| = 1/(2ζ) exactly (−3.01 dB for ζ = 1/√2);
// unit gain at DC. Direct form II transposed, one sample in, one out, no allocation.
// Stable for every ω_c < π/Ts (the prewarp needs ω_c below Nyquist).
// Units: ω_c in rad/s, Ts in s; the signal's own units.
#pragma once

namespace flexlab {

class SecondOrderLowPass {
 public:
  SecondOrderLowPass() = default;
  /// cutoff ω_c > 0 [rad/s] below π/Ts, damping ζ > 0, Ts > 0 [s]; std::invalid_argument
  /// naming "cutoff", "damping" or "Ts" otherwise.
  SecondOrderLowPass(double cutoff, double damping, double Ts);

  /// Filters one sample.
  double step(double x);
  /// Sets the filter's state to the steady state of a constant input x (output x).
  void reset(double x = 0.0);
  double output() const { return y_; }

 private:
  double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;  // y_k = b·x − a·y (a0 = 1)
  double s1_ = 0, s2_ = 0, y_ = 0;                      // transposed direct form II state
};

}  // namespace flexlab
