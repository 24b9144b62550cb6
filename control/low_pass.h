// SecondOrderLowPass: the discrete 2nd-order low-pass
//   H(s) = ω_c² / (s² + 2ζω_c s + ω_c²)
// sampled at Ts by the bilinear (Tustin) map with prewarping at ω_c, so the discrete
// filter's gain at ω_c equals |H(jω_c)| = 1/(2ζ) exactly (−3.01 dB for ζ = 1/√2);
// unit gain at DC. The low_pass section of control/second_order_section.h.
// Stable for every ω_c < π/Ts (the prewarp needs ω_c below Nyquist).
// Units: ω_c in rad/s, Ts in s; the signal's own units.
#pragma once

#include "control/second_order_section.h"

namespace flexlab {

class SecondOrderLowPass : public SecondOrderSection {
 public:
  SecondOrderLowPass() = default;
  /// cutoff ω_c > 0 [rad/s] below π/Ts, damping ζ > 0, Ts > 0 [s]; std::invalid_argument
  /// naming "cutoff", "damping" or "Ts" otherwise.
  SecondOrderLowPass(double cutoff, double damping, double Ts)
      : SecondOrderSection(SecondOrderSection::low_pass(cutoff, damping, Ts)) {}
};

}  // namespace flexlab
