// SecondOrderSection (control/second_order_section.h) against closed forms: the Tustin
// map sends z = e^{jωTs} to s = jK·tan(ωTs/2), so the discrete response at ω must equal
// the continuous H at that s — checked from a simulated sine's steady state (the
// section's step()) and from its state-space form; the notch's gain at ω is its depth,
// its DC and Nyquist-side gains 1; reset() starts at the steady state of a constant.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "control/second_order_section.h"

using namespace flexlab;
using cd = std::complex<double>;

namespace test_second_order_section {

// Continuous H(s) = (b2 s² + b1 s + b0)/(s² + a1 s + a0) at the s Tustin maps e^{jωTs} to.
cd tustin_image(double b2, double b1, double b0, double a1, double a0, double w, double Ts, double prewarp) {
  const double K = prewarp / std::tan(prewarp * Ts / 2);
  const cd s(0, K * std::tan(w * Ts / 2));
  return (b2 * s * s + b1 * s + b0) / (s * s + a1 * s + a0);
}

// The amplitude of the steady-state response to sin(ωt), sampled: a least-squares fit
// of a·sin + b·cos over the last 20 periods after 60 periods of transient.
double sine_gain(SecondOrderSection f, double w, double Ts) {
  const double period = 2 * std::numbers::pi / w;
  const int n0 = static_cast<int>(60 * period / Ts), n = static_cast<int>(20 * period / Ts);
  double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0;
  for (int k = 0; k < n0 + n; ++k) {
    const double t = k * Ts, y = f.step(std::sin(w * t));
    if (k < n0) continue;
    const double S = std::sin(w * t), C = std::cos(w * t);
    ss += S * S, sc += S * C, cc += C * C, ys += y * S, yc += y * C;
  }
  const double det = ss * cc - sc * sc, a = (ys * cc - yc * sc) / det, b = (yc * ss - ys * sc) / det;
  return std::hypot(a, b);
}

cd state_space_response(const SecondOrderSection& f, double w, double Ts) {
  const StateSpace s = f.state_space(Ts);
  const cd z = std::polar(1.0, w * Ts);
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(2, 2);
  const Eigen::MatrixXcd G = s.C.cast<cd>() * (z * I - s.A.cast<cd>()).inverse() * s.B.cast<cd>() + s.D.cast<cd>();
  return G(0, 0);
}

TEST(SecondOrderSection, ALowPassIsTheTustinImageOfItsH) {
  const double Ts = 1e-3, wc = 700, z = 0.5;
  const SecondOrderSection f = SecondOrderSection::low_pass(wc, z, Ts);
  for (double w : {1.0, 163.0, 700.0, 1395.0, 2500.0}) {
    SCOPED_TRACE(w);
    const cd h = tustin_image(0, 0, wc * wc, 2 * z * wc, wc * wc, w, Ts, wc);
    EXPECT_NEAR(std::abs(state_space_response(f, w, Ts) - h), 0.0, 1e-12 * (1 + std::abs(h)));
    EXPECT_NEAR(sine_gain(f, w, Ts), std::abs(h), 2e-3 * std::abs(h));
  }
  EXPECT_NEAR(std::abs(state_space_response(f, wc, Ts)), 1 / (2 * z), 1e-12);  // exact at the prewarp
}

TEST(SecondOrderSection, ANotchTakesItsDepthAtOmegaAndPassesTheRest) {
  const double Ts = 1e-3, w0 = 163, z = 0.3, depth = 0.05;
  const SecondOrderSection f = SecondOrderSection::notch(w0, z, depth, Ts);
  EXPECT_NEAR(std::abs(state_space_response(f, w0, Ts)), depth, 1e-12);
  EXPECT_NEAR(sine_gain(f, w0, Ts), depth, 2e-3);
  EXPECT_NEAR(std::abs(state_space_response(f, 1e-3, Ts)), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(state_space_response(f, 0.999 * std::numbers::pi / Ts, Ts)), 1.0, 1e-3);
  for (double w : {50.0, 140.0, 190.0, 600.0}) {
    const cd h = tustin_image(1, 2 * z * depth * w0, w0 * w0, 2 * z * w0, w0 * w0, w, Ts, w0);
    EXPECT_NEAR(std::abs(state_space_response(f, w, Ts) - h), 0.0, 1e-12);
  }
}

TEST(SecondOrderSection, ResetStartsAtTheSteadyStateOfAConstant) {
  for (SecondOrderSection f : {SecondOrderSection::low_pass(300, 0.7, 1e-3), SecondOrderSection::notch(163, 0.5, 0.1, 1e-3)}) {
    f.reset(1.3);
    for (int k = 0; k < 50; ++k) EXPECT_NEAR(f.step(1.3), 1.3, 1e-12);
  }
}

TEST(SecondOrderSection, RefusesWhatCannotBeSampled) {
  EXPECT_THROW(SecondOrderSection::low_pass(4000, 0.5, 1e-3), std::invalid_argument);  // above π/Ts
  EXPECT_THROW(SecondOrderSection::low_pass(100, 0, 1e-3), std::invalid_argument);
  EXPECT_THROW(SecondOrderSection::notch(100, 0.5, 1.5, 1e-3), std::invalid_argument);
  EXPECT_THROW(SecondOrderSection::notch(100, 0.5, 0.1, 0), std::invalid_argument);
  try {
    SecondOrderSection::notch(100, 0.5, -1, 1e-3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("depth"), std::string::npos) << e.what();
  }
}

}  // namespace test_second_order_section
