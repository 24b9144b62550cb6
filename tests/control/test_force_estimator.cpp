// ForceEstimator (control/force_estimator.h) and SecondOrderLowPass
// (control/low_pass.h) against independent results: the low-pass's DC gain, its
// exact −3 dB at the prewarped cutoff and its gain at 2ω_c from H(jω); the encoder's
// second difference exact on a parabola; a rigid pendulum integrated here (RK4 at a
// fine step) under a known tip-force history, whose force the estimator recovers
// from the angle alone (encoder) or from q̈ (accelerometer), with gravity
// compensated; a force with a radial part reporting its tangential projection.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "control/force_estimator.h"
#include "control/low_pass.h"

using namespace flexlab;

namespace test_force_estimator {

// Steady-state gain of the filter for a sine of frequency w [rad/s]: the amplitude
// over the last 20 periods after 40 periods of transient.
double sine_gain(SecondOrderLowPass f, double w, double Ts) {
  const double period = 2 * std::numbers::pi / w;
  const int n_transient = static_cast<int>(40 * period / Ts), n = static_cast<int>(20 * period / Ts);
  double peak = 0;
  for (int k = 0; k < n_transient + n; ++k) {
    const double y = f.step(std::sin(w * k * Ts));
    if (k >= n_transient) peak = std::max(peak, std::abs(y));
  }
  return peak;
}

double analytic_gain(double w, double wc, double zeta) {
  const double r = w / wc;
  return 1 / std::sqrt((1 - r * r) * (1 - r * r) + (2 * zeta * r) * (2 * zeta * r));
}

// A rigid arm J q̈ = τ + τ_g(q) + L1 f(t), τ_g = −m g r_c cos q (gravity −y, the arm in
// the x–y plane), integrated with RK4 at Ts/20 between samples; τ is held over each
// period. Returns q and q̈ at the samples.
struct RigidArm {
  double J = 0.39268, L1 = 0.5, mgr = 8.664;
  double tau_g(double q) const { return -mgr * std::cos(q); }
  double qdd(double q, double tau, double f) const { return (tau + tau_g(q) + L1 * f) / J; }
};

TEST(LowPass, UnitDcGainAndExactCutoff) {
  const double Ts = 1e-3, wc = 20, zeta = std::numbers::sqrt2 / 2;
  SecondOrderLowPass f(wc, zeta, Ts);
  double y = 0;
  for (int k = 0; k < 5000; ++k) y = f.step(3.0);
  EXPECT_NEAR(y, 3.0, 1e-12);
  EXPECT_NEAR(sine_gain(SecondOrderLowPass(wc, zeta, Ts), wc, Ts), 1 / (2 * zeta), 2e-4);  // −3.01 dB
  EXPECT_NEAR(sine_gain(SecondOrderLowPass(wc, zeta, Ts), 2 * wc, Ts), analytic_gain(2 * wc, wc, zeta), 1e-3);
  EXPECT_NEAR(sine_gain(SecondOrderLowPass(wc, 0.2, Ts), wc, Ts), 1 / (2 * 0.2), 2e-3);      // a resonant one
  SecondOrderLowPass g(wc, zeta, Ts);
  g.reset(2.0);
  EXPECT_NEAR(g.step(2.0), 2.0, 1e-12);  // reset() puts it in the steady state of its input
  EXPECT_THROW(SecondOrderLowPass(0, zeta, Ts), std::invalid_argument);
  EXPECT_THROW(SecondOrderLowPass(4000, zeta, Ts), std::invalid_argument);  // above π/Ts
  EXPECT_THROW(SecondOrderLowPass(wc, -1, Ts), std::invalid_argument);
  EXPECT_THROW(SecondOrderLowPass(wc, zeta, NAN), std::invalid_argument);
}

TEST(ForceEstimator, EncoderSecondDifferenceIsExactOnAParabola) {
  // q = a t²: q̈ = 2a exactly, so with τ = J·2a and no gravity the raw force is 0,
  // and with τ = 0 it is J·2a/L1 from the third sample on.
  ForceEstimatorParams p{.J = 0.4, .L1 = 0.5, .Ts = 1e-3};
  ForceEstimator e(p), f(p);
  const double a = 1.7;
  for (int k = 0; k < 10; ++k) {
    const double t = k * p.Ts, q = a * t * t;
    e.update(q, 0, p.J * 2 * a, 0);
    f.update(q, 0, 0, 0);
    if (k >= 2) {
      EXPECT_NEAR(e.raw(), 0.0, 1e-9) << k;
      EXPECT_NEAR(f.raw(), p.J * 2 * a / p.L1, 1e-9) << k;
    } else {
      EXPECT_EQ(f.raw(), 0.0);
    }
  }
}

TEST(ForceEstimator, RecoversATipForceOnARigidArmWithGravityCompensated) {
  const RigidArm arm;
  const double Ts = 1e-3;
  // The thesis's test: −2 N tangential for 1 s from t = 0.5 s; the arm held near 60°
  // (away from the vertical, so gravity matters) by a PD torque plus its weight.
  const auto force = [](double t) { return t >= 0.5 && t < 1.5 ? -2.0 : 0.0; };
  const double q_hold = std::numbers::pi / 3;
  for (AccelerationSource source : {AccelerationSource::encoder, AccelerationSource::accelerometer}) {
    ForceEstimator est({.J = arm.J, .L1 = arm.L1, .Ts = Ts, .source = source});
    ForceEstimator biased({.J = arm.J, .L1 = arm.L1, .Ts = Ts, .source = source});
    double q = q_hold, dq = 0, tau_prev = -arm.tau_g(q_hold), f_prev = 0;
    double max_err_settled = 0, at_rest = 0, at_rest_biased = 0;
    for (int k = 0; k < 2500; ++k) {
      const double t = k * Ts;
      // The sample at t: the accelerometer feels the torque and force of the period
      // that ends now; the estimator gets that torque.
      const double qdd_now = arm.qdd(q, tau_prev, f_prev);
      est.update(q, qdd_now, tau_prev, arm.tau_g(q));
      biased.update(q, qdd_now, tau_prev, 0.0);  // eq. 6-3 as printed: no gravity term
      const double tau = -arm.tau_g(q) + 40 * (q_hold - q) - 4 * dq;  // held over [t, t + Ts)
      if (t < 0.5) at_rest = std::max(at_rest, std::abs(est.estimate()));
      if (k == 499) at_rest_biased = std::abs(biased.estimate());  // its filter settled (e^{−ζω_c t} < 1e-3)
      if (t > 1.0 && t < 1.5) max_err_settled = std::max(max_err_settled, std::abs(est.estimate() - force(t)));
      // RK4 over the period with τ held and the force of this sample.
      const int sub = 20;
      const double h = Ts / sub;
      for (int i = 0; i < sub; ++i) {
        const double f = force(t);
        const double k1q = dq, k1v = arm.qdd(q, tau, f);
        const double k2q = dq + h / 2 * k1v, k2v = arm.qdd(q + h / 2 * k1q, tau, f);
        const double k3q = dq + h / 2 * k2v, k3v = arm.qdd(q + h / 2 * k2q, tau, f);
        const double k4q = dq + h * k3v, k4v = arm.qdd(q + h * k3q, tau, f);
        q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
        dq += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      }
      tau_prev = tau;
      f_prev = force(t);
    }
    const char* name = source == AccelerationSource::encoder ? "encoder" : "accelerometer";
    EXPECT_LT(at_rest, 1e-3) << name << ": at rest at 60° the compensated estimate is zero";
    EXPECT_NEAR(at_rest_biased, std::abs(arm.tau_g(q_hold)) / arm.L1, 0.05)
        << name << ": without τ_g the weight reads as a force of τ_g/L1";
    // Inside the pulse, after the filter's transient (time constant ~1/(ζω_c) = 0.07 s,
    // 0.5 s allowed): the estimate is the force, to the encoder's O(Ts²) second difference.
    EXPECT_LT(max_err_settled, 0.02) << name;
  }
}

TEST(ForceEstimator, ReportsTheTangentialPartOfAForce) {
  // A 3D force F at the tip r (|r⊥| = L1 from the axis z) makes the torque
  // (r × F)·z = L1·F_t; the rigid arm feels only that, so the estimate is F_t.
  const double L1 = 0.5, J = 0.39, Ts = 1e-3, q = 0.4;
  const double r[3] = {L1 * std::cos(q), L1 * std::sin(q), 0.5};
  const double F[3] = {1.2, -0.7, 3.0};
  const double torque = r[0] * F[1] - r[1] * F[0];
  const double tangential = -std::sin(q) * F[0] + std::cos(q) * F[1];
  ASSERT_NEAR(torque, L1 * tangential, 1e-12);
  ForceEstimator e({.J = J, .L1 = L1, .Ts = Ts, .source = AccelerationSource::accelerometer});
  e.reset();
  for (int k = 0; k < 3000; ++k) e.update(q, torque / J, 0.0, 0.0);  // at this instant: q̈ = torque/J
  EXPECT_NEAR(e.raw(), tangential, 1e-12);
  EXPECT_NEAR(e.estimate(), tangential, 1e-9);
}

TEST(ForceEstimator, BadParametersAreNamed) {
  const auto error_of = [](ForceEstimatorParams p) {
    try {
      ForceEstimator e(p);
    } catch (const std::invalid_argument& x) {
      return std::string(x.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of({.J = 0, .L1 = 0.5, .Ts = 1e-3}).rfind("J:", 0), 0u);
  EXPECT_EQ(error_of({.J = 0.4, .L1 = NAN, .Ts = 1e-3}).rfind("L1:", 0), 0u);
  EXPECT_EQ(error_of({.J = 0.4, .L1 = 0.5, .Ts = 0}).rfind("Ts:", 0), 0u);
  EXPECT_EQ(error_of({.J = 0.4, .L1 = 0.5, .Ts = 1e-3, .cutoff = -20}).rfind("cutoff:", 0), 0u);
  EXPECT_EQ(error_of({.J = 0.4, .L1 = 0.5, .Ts = 1e-3, .damping = 0}).rfind("damping:", 0), 0u);
}

}  // namespace test_force_estimator
