// PidController in closed loop with plants simulated here by their exact ZOH
// recursions: P-only steady-state error r/(1 + K·kp), integral action removing it,
// the derivative filter's ramp response against Kd·slope·(1 − e^{−t/Tf}) (backward
// Euler and Tustin, on the measurement and on the error), the derivative kick,
// saturation at every sample, anti-windup (back-calculation and conditional
// integration) against a naive clamped PI written here, bumpless gain changes,
// set_params with a bad field keeping the old law running, parameter validation,
// and the Controller interface (indices, signals, errors).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/pid.h"

#include "lti_fixtures.h"

namespace flexlab {
namespace test_pid {

using test::expect_invalid;

using Eigen::VectorXd;

/// τ ẏ = −y + K u, u held over each period h: y⁺ = a y + (1 − a) K u, a = e^{−h/τ}.
struct FirstOrderPlant {
  double K, tau, y = 0;
  void advance(double u, double h) {
    const double a = std::exp(-h / tau);
    y = a * y + (1 - a) * K * u;
  }
};

TEST(PidController, ProportionalOnlyLeavesTheClassicSteadyStateError) {
  const double K = 2, tau = 0.5, kp = 4, r = 1, h = 1e-3;
  PidParams p;
  p.kp = kp;
  PidController pid(p);
  FirstOrderPlant plant{K, tau};
  for (int k = 0; k < 20000; ++k) plant.advance(pid.step(k * h, plant.y, r), h);
  EXPECT_NEAR(r - plant.y, r / (1 + K * kp), 1e-12);
  EXPECT_NEAR(pid.error(), r / (1 + K * kp), 1e-9);
}

TEST(PidController, IntegralActionRemovesTheSteadyStateError) {
  const double K = 2, tau = 0.5, r = 1, h = 1e-3;
  PidParams p;
  p.kp = 4;
  p.ki = 6;
  PidController pid(p);
  FirstOrderPlant plant{K, tau};
  for (int k = 0; k < 20000; ++k) plant.advance(pid.step(k * h, plant.y, r), h);
  EXPECT_LT(std::abs(r - plant.y), 1e-9);
  EXPECT_NEAR(pid.i_term(), r / K, 1e-8);  // the integrator carries the whole steady input
}

TEST(PidController, DerivativeFilterRampResponseMatchesTheAnalyticFilter) {
  // x ramps at `slope` from t = 0: D(t) = kd·slope·(1 − e^{−t/Tf}), Tf = kd/(kp·N).
  const double kp = 1, kd = 0.5, N = 10, Tf = kd / (kp * N), slope = 3, h = 1e-4;
  struct Case {
    PidDiscretization disc;
    PidDerivativeOn on;
    double tol;  // backward Euler: O(h/Tf) = 2e-3; Tustin: O((h/Tf)²)
  };
  for (const Case c : {Case{PidDiscretization::backward_euler, PidDerivativeOn::measurement, 1e-3},
                       Case{PidDiscretization::backward_euler, PidDerivativeOn::error, 1e-3},
                       Case{PidDiscretization::tustin, PidDerivativeOn::measurement, 1e-6},
                       Case{PidDiscretization::tustin, PidDerivativeOn::error, 1e-6}}) {
    PidParams p;
    p.kp = kp;
    p.kd = kd;
    p.n = N;
    p.discretization = c.disc;
    p.derivative_on = c.on;
    PidController pid(p);
    EXPECT_DOUBLE_EQ(p.filter_time(), Tf);
    double worst = 0;
    for (int k = 0; k <= 5000; ++k) {  // 10 Tf
      const double t = k * h;
      // on the measurement x = −y: y falls; on the error x = e = r: r rises
      if (c.on == PidDerivativeOn::measurement)
        pid.step(t, -slope * t, 0.0);
      else
        pid.step(t, 0.0, slope * t);
      const double expected = kd * slope * (1 - std::exp(-t / Tf));
      worst = std::max(worst, std::abs(pid.d_term() - expected));
    }
    EXPECT_LT(worst, c.tol * kd * slope) << "discretization " << int(c.disc) << " on " << int(c.on);
    EXPECT_NEAR(pid.d_term(), kd * slope * (1 - std::exp(-10.0)), c.tol * kd * slope);
  }
}

TEST(PidController, DerivativeOnMeasurementHasNoKick) {
  PidParams p;
  p.kp = 1;
  p.kd = 0.2;  // Tf = 0.02
  const double h = 1e-3;
  PidController on_y(p);
  p.derivative_on = PidDerivativeOn::error;
  PidController on_e(p);
  for (int k = 0; k < 5; ++k) {
    on_y.step(k * h, 0.0, 0.0);
    on_e.step(k * h, 0.0, 0.0);
  }
  on_y.step(5 * h, 0.0, 1.0);  // reference step of 1
  on_e.step(5 * h, 0.0, 1.0);
  EXPECT_EQ(on_y.d_term(), 0.0);
  EXPECT_NEAR(on_e.d_term(), 0.2 / (0.02 + h) * 1.0, 1e-12);  // backward Euler: kd/(Tf + h)·Δr
}

TEST(PidController, OutputLimitsHoldAtEverySample) {
  PidParams p;
  p.kp = 50;
  p.ki = 200;
  p.kd = 2;
  p.u_min = -0.7;
  p.u_max = 1.3;
  p.u_bias = 0.4;
  PidController pid(p);
  FirstOrderPlant plant{1, 0.2};
  const double h = 1e-3;
  int saturated = 0, unsaturated = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * h;
    const double r = std::sin(2 * t) + (std::fmod(t, 3.0) < 1.5 ? 0.5 : -0.5);
    const double noise = 1e-3 * std::sin(977 * t);
    const double u = pid.step(t, plant.y + noise, r);
    ASSERT_GE(u, p.u_min) << t;
    ASSERT_LE(u, p.u_max) << t;
    const double v = pid.output_unsaturated();
    EXPECT_EQ(pid.saturated(), v < p.u_min || v > p.u_max);
    EXPECT_EQ(u, std::clamp(v, p.u_min, p.u_max));
    (pid.saturated() ? saturated : unsaturated)++;
    plant.advance(u, h);
  }
  EXPECT_GT(saturated, 100);  // the test did exercise both regimes
  EXPECT_GT(unsaturated, 100);
}

// Integrator plant ẏ = u (ZOH: y⁺ = y + h u), |u| ≤ 1, PI kp = 1, ki = 0.5 (Ti = 2 s),
// reference step 10 at t = 0: the output saturates for ~10 s.
struct WindupRun {
  double overshoot = 0;         // max y − r
  double saturated_after = 0;   // time u stays at u_max after y first exceeds r [s]
  double max_excess = 0;        // max |v − u| while saturated (the wound-up amount)
};

template <class Step>
WindupRun run_windup(Step&& step) {
  const double h = 0.01, r = 10;
  double y = 0, t_cross = -1, t_leave = -1;
  WindupRun out;
  for (int k = 0; k < 6000; ++k) {
    const double t = k * h;
    double v = 0;
    const double u = step(t, y, r, v);
    out.max_excess = std::max(out.max_excess, std::abs(v - u));
    if (t_cross < 0 && y > r) t_cross = t;
    if (t_cross >= 0 && t_leave < 0 && u < 1.0) t_leave = t;
    out.overshoot = std::max(out.overshoot, y - r);
    y += h * u;
  }
  out.saturated_after = t_leave - t_cross;
  return out;
}

TEST(PidController, AntiWindupLeavesSaturationPromptly) {
  PidParams p;
  p.kp = 1;
  p.ki = 0.5;
  p.u_min = -1;
  p.u_max = 1;
  // Naive: the same PI law, integrator unprotected, output clamped.
  double I = 0, e_prev = 0;
  bool first = true;
  const WindupRun naive = run_windup([&](double, double y, double r, double& v) {
    if (!first) I += p.ki * 0.01 * e_prev;
    first = false;
    const double e = r - y;
    e_prev = e;
    v = p.kp * e + I;
    return std::clamp(v, -1.0, 1.0);
  });
  for (PidAntiWindup aw : {PidAntiWindup::back_calculation, PidAntiWindup::conditional_integration}) {
    PidParams q = p;
    q.anti_windup = aw;
    PidController pid(q);
    const WindupRun r = run_windup([&](double t, double y, double ref, double& v) {
      const double u = pid.step(t, y, ref);
      v = pid.output_unsaturated();
      return u;
    });
    // The protected loop leaves saturation within 0.1 s of crossing the reference
    // and overshoots by less than 1.5; the naive one stays saturated for seconds and
    // overshoots by several times that.
    EXPECT_GE(r.saturated_after, 0) << int(aw);
    EXPECT_LT(r.saturated_after, 0.1) << int(aw);
    EXPECT_LT(r.overshoot, 1.5) << int(aw);
    EXPECT_GT(naive.saturated_after, 5.0);
    EXPECT_GT(naive.overshoot, 5 * r.overshoot) << int(aw);
    // While saturated v − u stays bounded by its value at the step, kp·e − u_max = 9
    // (back-calculation: I settles at u_max, its steady excess ki·e·Tt = e; conditional
    // integration: I stays 0); the naive integrator winds up to ~25 beyond it.
    EXPECT_LT(r.max_excess, 9.0 + 1e-9) << int(aw);
    EXPECT_GT(naive.max_excess, 2 * r.max_excess);
  }
}

TEST(PidController, BackCalculationIsStableForAnyPeriod) {
  // h ≫ Tt: the tracking term (1 − e^{−h/Tt})(u − v) never overcorrects.
  PidParams p;
  p.kp = 1;
  p.ki = 100;
  p.tt = 1e-3;
  p.u_max = 1;
  p.u_min = -1;
  PidController pid(p);
  for (int k = 0; k < 1000; ++k) {
    pid.step(k * 0.1, 0.0, 5.0);  // e = 5 forever, saturated
    ASSERT_TRUE(std::isfinite(pid.i_term()));
    EXPECT_LT(std::abs(pid.i_term()), 100 * 5 * 0.1 + 10);  // ≤ ki·e·h + |u − P|
  }
}

TEST(PidController, SetParamsIsBumpless) {
  PidParams p;
  p.kp = 2;
  p.ki = 1;
  p.kd = 0.1;
  p.u_bias = 0.2;
  PidParams q = p;
  q.kp = 6;
  q.ki = 3;
  q.kd = 0.3;
  q.u_bias = -0.1;
  PidController pid(p);
  FirstOrderPlant plant{1, 1};
  const double h = 1e-3, r = 1;
  std::vector<double> u, e;
  for (int k = 0; k < 20000; ++k) {
    if (k == 1000) {
      const double v_before = pid.output_unsaturated();
      pid.set_params(q);
      EXPECT_NEAR(pid.output_unsaturated(), v_before, 1e-12);
      EXPECT_EQ(pid.params().kp, 6);
    }
    u.push_back(pid.step(k * h, plant.y, r));
    e.push_back(pid.error());
    plant.advance(u.back(), h);
  }
  double typical = 0;
  for (int k = 990; k < 1000; ++k) typical = std::max(typical, std::abs(u[k] - u[k - 1]));
  const double jump = std::abs(u[1000] - u[999]);
  EXPECT_LT(jump, 10 * typical);
  // Switching the gains without re-initialising I would jump by about
  // Δkp·e + Δu_bias + ΔD; that is large here, so the check above is meaningful.
  const double naive_jump = std::abs((q.kp - p.kp) * e[999] + (q.u_bias - p.u_bias));
  EXPECT_GT(naive_jump, 100 * jump) << "e = " << e[999];
  // and the new gains act afterwards: the loop still settles (integral action)
  EXPECT_LT(std::abs(e.back()), 1e-3);
}

TEST(PidController, SetParamsWithABadFieldKeepsTheOldLaw) {
  PidParams p;
  p.kp = 3;
  p.ki = 2;
  p.kd = 0.05;
  p.u_min = -2;
  p.u_max = 2;
  PidController a(p), b(p);
  FirstOrderPlant pa{1.5, 0.3}, pb{1.5, 0.3};
  const double h = 2e-3;
  for (int k = 0; k < 400; ++k) {
    if (k == 200) {
      PidParams bad = p;
      bad.kp = NAN;
      expect_invalid([&] { a.set_params(bad); }, "pid.kp: must be finite");
      bad = p;
      bad.u_min = 3;
      expect_invalid([&] { a.set_params(bad); }, "pid.u_min: must be < u_max");
      EXPECT_EQ(a.params().kp, 3);
      EXPECT_EQ(a.params().u_min, -2);
    }
    const double r = k < 100 ? 0.5 : 1.0;
    const double ua = a.step(k * h, pa.y, r), ub = b.step(k * h, pb.y, r);
    ASSERT_EQ(ua, ub) << k;
    pa.advance(ua, h);
    pb.advance(ub, h);
  }
}

TEST(PidController, ParamsValidationNamesTheField) {
  auto bad = [](auto edit, const std::string& msg) {
    PidParams p;
    p.kp = 1;
    p.ki = 1;
    edit(p);
    expect_invalid([&] { p.validate(); }, msg);
    expect_invalid([&] { PidController c(p); }, msg);
  };
  bad([](PidParams& p) { p.kp = NAN; }, "pid.kp: must be finite");
  bad([](PidParams& p) { p.ki = -1; }, "pid.ki: must be >= 0");
  bad([](PidParams& p) { p.kd = INFINITY; }, "pid.kd: must be finite");
  bad([](PidParams& p) { p.kd = -0.1; }, "pid.kd: must be >= 0");
  bad([](PidParams& p) { p.n = 0; }, "pid.n: must be > 0");
  bad([](PidParams& p) { p.n = NAN; }, "pid.n: must be finite");
  bad([](PidParams& p) { p.tf = -1; }, "pid.tf: must be >= 0");
  bad([](PidParams& p) { p.tt = NAN; }, "pid.tt: must be finite");
  bad([](PidParams& p) { p.u_bias = NAN; }, "pid.u_bias: must be finite");
  bad([](PidParams& p) { p.u_max = INFINITY; }, "pid.u_max: must be finite");
  bad([](PidParams& p) { p.u_min = -INFINITY; }, "pid.u_min: must be finite");
  bad([](PidParams& p) { p.u_min = 1, p.u_max = 1; }, "pid.u_min: must be < u_max");
  bad([](PidParams& p) { p.measurement_index = -1; }, "pid.measurement_index: must be >= 0");
  bad([](PidParams& p) { p.reference_index = -2; }, "pid.reference_index: must be >= 0");
  bad([](PidParams& p) { p.kp = 0, p.kd = 1; }, "pid.tf: must be > 0 when kd > 0 and kp = 0");
  bad([](PidParams& p) { p.kp = 0; }, "pid.tt: must be > 0 when ki > 0, kp = 0");
  // the same with explicit times is fine, as are the defaults
  PidParams ok;
  EXPECT_NO_THROW(ok.validate());
  ok.kd = 1;
  ok.tf = 0.01;
  ok.ki = 1;
  ok.tt = 0.5;
  EXPECT_NO_THROW(ok.validate());
  EXPECT_EQ(ok.filter_time(), 0.01);
  EXPECT_EQ(ok.tracking_time(), 0.5);
  // defaults: Tf = Td/N, Tt = √(Ti·Td), or Ti without derivative
  PidParams d;
  d.kp = 2, d.ki = 4, d.kd = 0.5;
  EXPECT_DOUBLE_EQ(d.filter_time(), 0.25 / 10);
  EXPECT_DOUBLE_EQ(d.tracking_time(), std::sqrt(0.5 * 0.25));
  d.kd = 0;
  EXPECT_DOUBLE_EQ(d.tracking_time(), 0.5);
}

TEST(PidController, ControllerInterfaceIndicesSignalsAndErrors) {
  PidParams p;
  p.kp = 2;
  p.ki = 1;
  p.u_bias = 0.5;
  p.measurement_index = 2;
  p.reference_index = 1;
  PidController pid(p);
  Controller& c = pid;
  EXPECT_EQ(c.name(), "pid");
  EXPECT_EQ(c.num_actuators(), 1);
  c.reset(1.0);
  const VectorXd y = (VectorXd(3) << 9, 9, 0.25).finished();
  const VectorXd r = (VectorXd(2) << 9, 1.0).finished();
  VectorXd u = c.update(1.0, y, r);
  ASSERT_EQ(u.size(), 1);
  EXPECT_DOUBLE_EQ(u(0), 0.5 + 2 * 0.75);
  u = c.update(1.1, y, r);
  EXPECT_NEAR(u(0), 0.5 + 2 * 0.75 + 1 * 0.1 * 0.75, 1e-15);
  const std::vector<std::string> labels = c.signal_labels();
  const VectorXd s = c.signals();
  ASSERT_EQ(labels.size(), 6u);
  ASSERT_EQ(s.size(), 6);
  EXPECT_EQ(labels[0], "e");
  EXPECT_EQ(labels[5], "saturated");
  EXPECT_NEAR(s(0), 0.75, 1e-15);   // e
  EXPECT_NEAR(s(1), 1.5, 1e-15);    // P
  EXPECT_NEAR(s(2), 0.075, 1e-15);  // I
  EXPECT_EQ(s(3), 0.0);             // D (kd = 0)
  EXPECT_EQ(s(4), u(0));            // v
  EXPECT_EQ(s(5), 0.0);
  // empty reference: r = 0
  EXPECT_NEAR(c.update(1.2, y, VectorXd())(0), 0.5 + 2 * -0.25 + 0.075 + 0.1 * 0.75, 1e-15);
  // errors leave the state alone
  PidController twin(p);
  twin.reset(1.0);
  twin.update(1.0, y, r);
  twin.update(1.1, y, r);
  twin.update(1.2, y, VectorXd());
  expect_invalid([&] { c.update(1.3, VectorXd::Zero(2), r); },
                 "PidController::update: y has 2 entries, pid.measurement_index = 2");
  expect_invalid([&] { c.update(1.3, y, VectorXd::Zero(1)); }, "pid.reference_index = 1");
  expect_invalid([&] { c.update(1.1, y, r); }, "is before the previous update");
  VectorXd ynan = y;
  ynan(2) = NAN;
  expect_invalid([&] { c.update(1.3, ynan, r); }, "y_m is not finite");
  expect_invalid([&] { c.update(NAN, y, r); }, "t must be finite");
  EXPECT_EQ(c.update(1.3, y, r)(0), twin.update(1.3, y, r)(0));
  expect_invalid([&] { c.reset(NAN); }, "PidController::reset: t0");
  c.reset(5.0);
  expect_invalid([&] { c.update(4.0, y, r); }, "before the reset time");
}


// take_over() (a live switch to this PID): the first output is the loop's last command,
// the integral set to make it so; from there the law integrates as usual — the second
// output is that command plus ki·h·e (y and r held: P unchanged, D = 0).
TEST(PidController, TakingOverContinuesTheLoopsCommand) {
  PidParams p;
  p.kp = 10;
  p.ki = 5;
  p.kd = 1;
  p.tf = 0.01;
  p.u_bias = 2;
  p.u_min = -20;
  p.u_max = 20;
  PidController c(p);
  c.take_over(1.0, Eigen::VectorXd::Constant(1, 7.0), Eigen::VectorXd());
  EXPECT_DOUBLE_EQ(c.step(1.0, 0.3, 0.5), 7.0);
  EXPECT_NEAR(c.step(1.001, 0.3, 0.5), 7.0 + 5 * 0.001 * 0.2, 1e-12);
  // beyond the limits: the limit; a plain reset starts from I = 0
  c.take_over(2.0, Eigen::VectorXd::Constant(1, 100.0), Eigen::VectorXd());
  EXPECT_DOUBLE_EQ(c.step(2.0, 0.3, 0.5), 20.0);
  c.reset(3.0);
  EXPECT_NEAR(c.step(3.0, 0.3, 0.5), 2 + 10 * 0.2, 1e-12);
}

}  // namespace test_pid
}  // namespace flexlab
