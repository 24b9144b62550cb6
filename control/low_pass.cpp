#include "control/low_pass.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace flexlab {

SecondOrderLowPass::SecondOrderLowPass(double cutoff, double damping, double Ts) {
  if (!std::isfinite(Ts) || !(Ts > 0)) throw std::invalid_argument("Ts: must be a finite number > 0");
  if (!std::isfinite(cutoff) || !(cutoff > 0) || !(cutoff < std::numbers::pi / Ts)) {
    throw std::invalid_argument("cutoff: must be > 0 and below the Nyquist frequency π/Ts [rad/s]");
  }
  if (!std::isfinite(damping) || !(damping > 0)) throw std::invalid_argument("damping: must be a finite number > 0");
  // s = K (z − 1)/(z + 1) with K = ω_c / tan(ω_c Ts / 2) (prewarped at ω_c).
  const double K = cutoff / std::tan(cutoff * Ts / 2);
  const double w2 = cutoff * cutoff, d = K * K + 2 * damping * cutoff * K + w2;
  b0_ = w2 / d;
  b1_ = 2 * w2 / d;
  b2_ = w2 / d;
  a1_ = 2 * (w2 - K * K) / d;
  a2_ = (K * K - 2 * damping * cutoff * K + w2) / d;
}

double SecondOrderLowPass::step(double x) {
  y_ = b0_ * x + s1_;
  s1_ = b1_ * x - a1_ * y_ + s2_;
  s2_ = b2_ * x - a2_ * y_;
  return y_;
}

void SecondOrderLowPass::reset(double x) {
  // Steady state of a constant x (DC gain 1): y = x, s1 = y − b0 x, s2 = b2 x − a2 y.
  y_ = x;
  s2_ = b2_ * x - a2_ * x;
  s1_ = x - b0_ * x;
}

}  // namespace flexlab
