#include "control/second_order_section.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace flexlab {

namespace {

void require_below_nyquist(const char* name, double w, double Ts) {
  if (!std::isfinite(w) || !(w > 0) || !(w < std::numbers::pi / Ts))
    throw std::invalid_argument(std::string(name) + ": must be > 0 and below the Nyquist frequency π/Ts [rad/s]");
}

void require_ts(double Ts) {
  if (!std::isfinite(Ts) || !(Ts > 0)) throw std::invalid_argument("Ts: must be a finite number > 0");
}

}  // namespace

SecondOrderSection SecondOrderSection::tustin(double b2, double b1, double b0, double a1, double a0, double Ts,
                                              double prewarp) {
  require_ts(Ts);
  require_below_nyquist("prewarp", prewarp, Ts);
  for (double c : {b2, b1, b0, a1, a0})
    if (!std::isfinite(c)) throw std::invalid_argument("coefficients: must be finite");
  // (z + 1)² H(K (z − 1)/(z + 1)): numerator and denominator in powers of z.
  const double K = prewarp / std::tan(prewarp * Ts / 2), K2 = K * K;
  const double d = K2 + a1 * K + a0;
  SecondOrderSection s;
  s.b0_ = (b2 * K2 + b1 * K + b0) / d;
  s.b1_ = (2 * b0 - 2 * b2 * K2) / d;
  s.b2_ = (b2 * K2 - b1 * K + b0) / d;
  s.a1_ = (2 * a0 - 2 * K2) / d;
  s.a2_ = (K2 - a1 * K + a0) / d;
  return s;
}

SecondOrderSection SecondOrderSection::low_pass(double cutoff, double damping, double Ts) {
  require_ts(Ts);
  require_below_nyquist("cutoff", cutoff, Ts);
  if (!std::isfinite(damping) || !(damping > 0)) throw std::invalid_argument("damping: must be a finite number > 0");
  const double w2 = cutoff * cutoff;
  return tustin(0, 0, w2, 2 * damping * cutoff, w2, Ts, cutoff);
}

SecondOrderSection SecondOrderSection::notch(double omega, double zeta, double depth, double Ts) {
  require_ts(Ts);
  require_below_nyquist("omega", omega, Ts);
  if (!std::isfinite(zeta) || !(zeta > 0)) throw std::invalid_argument("zeta: must be a finite number > 0");
  if (!std::isfinite(depth) || depth < 0 || depth > 1) throw std::invalid_argument("depth: must be in [0, 1]");
  const double w2 = omega * omega;
  return tustin(1, 2 * zeta * depth * omega, w2, 2 * zeta * omega, w2, Ts, omega);
}

double SecondOrderSection::step(double x) {
  y_ = b0_ * x + s1_;
  s1_ = b1_ * x - a1_ * y_ + s2_;
  s2_ = b2_ * x - a2_ * y_;
  return y_;
}

void SecondOrderSection::reset(double x) {
  // Steady state of a constant x: y = g x with the DC gain g; s1 = y − b0 x, s2 = b2 x − a2 y.
  const double g = (b0_ + b1_ + b2_) / (1 + a1_ + a2_);
  y_ = g * x;
  s2_ = b2_ * x - a2_ * y_;
  s1_ = y_ - b0_ * x;
}

// y = b0 x + s1;  s1⁺ = b1 x − a1 y + s2 = −a1 s1 + s2 + (b1 − a1 b0) x;  s2⁺ = −a2 s1 + (b2 − a2 b0) x.
StateSpace SecondOrderSection::state_space(double Ts) const {
  StateSpace s;
  s.Ts = Ts;
  s.A = Eigen::MatrixXd(2, 2);
  s.A << -a1_, 1, -a2_, 0;
  s.B = Eigen::MatrixXd(2, 1);
  s.B << b1_ - a1_ * b0_, b2_ - a2_ * b0_;
  s.C = Eigen::MatrixXd(1, 2);
  s.C << 1, 0;
  s.D = Eigen::MatrixXd::Constant(1, 1, b0_);
  return s;
}

}  // namespace flexlab
