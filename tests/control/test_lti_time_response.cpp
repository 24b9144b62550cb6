// step_response / impulse_response / simulate against closed forms: first order
// K(1 − e^{−t/τ}), a lightly damped second order, impulse = d/dt step (analytic and
// by central differences of the computed step), D excluded from the continuous
// impulse, discrete step and unit-area impulse sums, MIMO columns, the stiff
// structure's modal step response, lsim of a ZOH model against the piecewise analytic
// solution; size limits and argument errors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "control/discretize.h"
#include "control/time_response.h"
#include "lti_fixtures.h"

namespace flexlab {
namespace test_lti_time_response {

using test::M1;
using test::expect_invalid;

using Eigen::MatrixXd;
using Eigen::VectorXd;

// ωn²/(s² + 2ζωn s + ωn²), position output.
StateSpace second_order(double wn, double zeta) {
  return StateSpace{(MatrixXd(2, 2) << 0, 1, -wn * wn, -2 * zeta * wn).finished(),
                    (MatrixXd(2, 1) << 0, wn * wn).finished(), (MatrixXd(1, 2) << 1, 0).finished(),
                    M1(0), 0};
}

TEST(LtiTimeResponse, StepFirstOrderIsExponential) {
  const double K = 1.5, tau = 0.3;
  const StateSpace s{M1(-1 / tau), M1(K / tau), M1(1), M1(0), 0};
  const TimeResponse r = step_response(s, 2.0, 0.01);
  ASSERT_EQ(r.t.size(), 201);
  ASSERT_EQ(r.y.size(), 1u);
  ASSERT_EQ(r.y[0].rows(), 1);
  ASSERT_EQ(r.y[0].cols(), 201);
  EXPECT_DOUBLE_EQ(r.t(200), 2.0);
  for (Eigen::Index i = 0; i < r.t.size(); ++i)
    EXPECT_NEAR(r.y[0](0, i), K * (1 - std::exp(-r.t(i) / tau)), 1e-13) << r.t(i);
}

TEST(LtiTimeResponse, StepLightlyDampedSecondOrderClosedForm) {
  const double wn = 12, zeta = 0.02, wd = wn * std::sqrt(1 - zeta * zeta);
  const TimeResponse r = step_response(second_order(wn, zeta), 10.0, 1e-3);
  double worst = 0;
  for (Eigen::Index i = 0; i < r.t.size(); ++i) {
    const double t = r.t(i);
    const double y = 1 - std::exp(-zeta * wn * t) *
                             (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    worst = std::max(worst, std::abs(r.y[0](0, i) - y));
  }
  EXPECT_LT(worst, 1e-11);  // 10 000 exact ZOH steps, each ~ε
}

TEST(LtiTimeResponse, ImpulseIsTheDerivativeOfTheStep) {
  const double wn = 12, zeta = 0.02, wd = wn * std::sqrt(1 - zeta * zeta);
  const StateSpace s = second_order(wn, zeta);
  const double dt = 1e-4;
  const TimeResponse h = impulse_response(s, 3.0, dt);
  const TimeResponse st = step_response(s, 3.0, dt);
  double worst_exact = 0, worst_fd = 0;
  for (Eigen::Index i = 1; i + 1 < h.t.size(); ++i) {
    const double t = h.t(i);
    const double exact = wn / std::sqrt(1 - zeta * zeta) * std::exp(-zeta * wn * t) * std::sin(wd * t);
    worst_exact = std::max(worst_exact, std::abs(h.y[0](0, i) - exact));
    const double fd = (st.y[0](0, i + 1) - st.y[0](0, i - 1)) / (2 * dt);
    worst_fd = std::max(worst_fd, std::abs(h.y[0](0, i) - fd));
  }
  EXPECT_LT(worst_exact, 1e-10);
  // central difference error ≤ dt²/6 · max|y'''| ≈ dt²/6 · ωn³ ≈ 3e-6
  EXPECT_LT(worst_fd, 5e-6);
  EXPECT_EQ(h.y[0](0, 0), 0.0);  // C B = 0 for the position output
}

TEST(LtiTimeResponse, ContinuousImpulseExcludesTheFeedthrough) {
  // K/(τs + 1) + D: impulse K/τ e^{−t/τ} (the D·δ(t) term is not representable).
  const double K = 2, tau = 0.5;
  const StateSpace s{M1(-1 / tau), M1(K / tau), M1(1), M1(7.0), 0};
  const TimeResponse h = impulse_response(s, 1.0, 0.1);
  for (Eigen::Index i = 0; i < h.t.size(); ++i)
    EXPECT_NEAR(h.y[0](0, i), K / tau * std::exp(-h.t(i) / tau), 1e-13);
  // the step includes it: y(0) = D
  EXPECT_NEAR(step_response(s, 1.0, 0.1).y[0](0, 0), 7.0, 1e-15);
}

TEST(LtiTimeResponse, DiscreteStepAndUnitAreaImpulse) {
  // x⁺ = a x + b u, y = c x + d u: step y_k = d + c b (1 − a^k)/(1 − a);
  // impulse (u_0 = 1/Ts) y_0 = d/Ts, y_k = c a^{k−1} b/Ts.
  const double a = 0.8, b = 0.5, c = 2, d = 0.1, Ts = 0.05;
  const StateSpace s{M1(a), M1(b), M1(c), M1(d), Ts};
  const TimeResponse st = step_response(s, 1.0, 0.0);  // dt = 0: sys.Ts
  const TimeResponse h = impulse_response(s, 1.0, Ts);
  ASSERT_EQ(st.t.size(), 21);
  ASSERT_EQ(h.t.size(), 21);
  EXPECT_NEAR(st.t(20), 1.0, 1e-15);
  double sum = 0;
  for (int k = 0; k <= 20; ++k) {
    EXPECT_NEAR(st.y[0](0, k), d + c * b * (1 - std::pow(a, k)) / (1 - a), 1e-14) << k;
    const double hk = k == 0 ? d / Ts : c * std::pow(a, k - 1) * b / Ts;
    EXPECT_NEAR(h.y[0](0, k), hk, 1e-13) << k;
    sum += Ts * h.y[0](0, k);
    EXPECT_NEAR(sum, st.y[0](0, k), 1e-13) << k;
  }
}

TEST(LtiTimeResponse, MimoResponsesPerInput) {
  // Two decoupled first-order channels and a cross term through D: y0 = x0 + 0.5 u1.
  const StateSpace s{(MatrixXd(2, 2) << -1, 0, 0, -4).finished(), MatrixXd::Identity(2, 2),
                     MatrixXd::Identity(2, 2), (MatrixXd(2, 2) << 0, 0.5, 0, 0).finished(), 0};
  const TimeResponse r = step_response(s, 1.0, 0.05);
  ASSERT_EQ(r.y.size(), 2u);
  for (Eigen::Index i = 0; i < r.t.size(); ++i) {
    const double t = r.t(i);
    EXPECT_NEAR(r.y[0](0, i), 1 - std::exp(-t), 1e-14);
    EXPECT_NEAR(r.y[0](1, i), 0.0, 1e-15);
    EXPECT_NEAR(r.y[1](0, i), 0.5, 1e-15);
    EXPECT_NEAR(r.y[1](1, i), (1 - std::exp(-4 * t)) / 4, 1e-14);
  }
}

/// A mode's unit-force step response η(t) = (1 − a11(t))/ω² for η̈ + 2σ η̇ + ω² η = 1,
/// a11 = e^{−σt}(cos ω_d t + (σ/ω_d) sin ω_d t), ω_d = √(ω² − σ²); long double.
long double modal_step(long double w2, long double sg, long double t) {
  const long double wd = std::sqrt(w2 - sg * sg);
  const long double a11 = std::exp(-sg * t) * (std::cos(wd * t) + sg / wd * std::sin(wd * t));
  return (1.0L - a11) / w2;
}

TEST(LtiTimeResponse, StiffStructureStepAgainstModalClosedForm) {
  // Positions q = Φ η, y = H q, each mode's η_k = b̃_k·modal_step. In physical
  // coordinates (entries of A to 1e10) the modes are only defined to δ(ω_k²) ≈
  // ε·ω_max² (K rounded to doubles): the error is held to the first-order bound
  // Σ_k |HΦ_k b̃_k| |∂η_k/∂ω_k²| δ, plus 1e-12 of the response.
  const unsigned seed = 2;
  const double zeta = 0.01, eps = std::numeric_limits<double>::epsilon();
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, zeta, seed);
  const MatrixXd& Phi = s.Phi;
  const VectorXd bm = Phi.transpose() * s.B.bottomRows(25);
  const MatrixXd HPhi = s.H.leftCols(25) * Phi;
  const double delta = eps * s.omega.maxCoeff() * s.omega.maxCoeff();
  const TimeResponse r = step_response(StateSpace{s.A, s.B, s.H, MatrixXd::Zero(2, 1), 0}, 0.5, 1e-3);
  double worst_ratio = 0;
  for (Eigen::Index i = 0; i < r.t.size(); i += 25) {
    const long double t = r.t(i);
    VectorXd eta(25);
    double bound = 0;
    for (int k = 0; k < 25; ++k) {
      const long double w2 = s.omega(k) * s.omega(k), sg = zeta * s.omega(k), h = 1e-4L * w2;
      eta(k) = double(modal_step(w2, sg, t)) * bm(k);
      const long double d = (modal_step(w2 + h, sg, t) - modal_step(w2 - h, sg, t)) / (2 * h);
      bound += HPhi.col(k).norm() * std::abs(bm(k)) * std::abs(double(d)) * delta;
    }
    const VectorXd y = HPhi * eta;
    const double err = (r.y[0].col(i) - y).norm();
    bound += 1e-12 * y.norm();
    EXPECT_LE(err, bound) << "t = " << r.t(i);
    worst_ratio = std::max(worst_ratio, err / bound);
  }
  EXPECT_LT(worst_ratio, 0.5);  // well inside the bound, not just at it
}

TEST(LtiTimeResponse, SimulateZohModelAgainstPiecewiseAnalyticSolution) {
  // ẋ = −x/τ + (K/τ) u, x(0) = x0, u = 0 for t < 0.5, u = 2 afterwards (on the grid).
  const double K = 3, tau = 0.4, Ts = 0.01, x0 = -1.2;
  const StateSpace d = c2d_zoh(StateSpace{M1(-1 / tau), M1(K / tau), M1(1), M1(0.5), 0}, Ts);
  const int N = 200;
  MatrixXd u = MatrixXd::Zero(1, N);
  u.rightCols(N - 50).setConstant(2.0);
  const MatrixXd y = simulate(d, u, VectorXd::Constant(1, x0));
  ASSERT_EQ(y.rows(), 1);
  ASSERT_EQ(y.cols(), N);
  for (int k = 0; k < N; ++k) {
    const double t = k * Ts;
    double x;
    if (k <= 50) {
      x = x0 * std::exp(-t / tau);
    } else {
      const double x50 = x0 * std::exp(-0.5 / tau), tt = t - 0.5;
      x = x50 * std::exp(-tt / tau) + K * 2 * (1 - std::exp(-tt / tau));
    }
    EXPECT_NEAR(y(0, k), x + 0.5 * u(0, k), 1e-13) << k;
  }
  // empty x0 means zeros
  const MatrixXd y0 = simulate(d, u.leftCols(10), VectorXd());
  EXPECT_EQ(y0.cwiseAbs().maxCoeff(), 0.0);
}

TEST(LtiTimeResponse, LimitsAndBadArguments) {
  const StateSpace c{M1(-1), M1(1), M1(1), M1(0), 0};
  const StateSpace d{M1(0.5), M1(1), M1(1), M1(0), 0.1};
  expect_invalid([&] { (void)step_response(c, 1e3, 1e-6); }, "step_response: dt: t_end/dt");
  expect_invalid([&] { (void)impulse_response(c, 1.0, 1e-9); }, "impulse_response: dt");
  expect_invalid([&] { (void)step_response(c, 1.0, 0.0); }, "dt must be finite and > 0");
  expect_invalid([&] { (void)step_response(c, 1.0, NAN); }, "dt must be finite");
  expect_invalid([&] { (void)step_response(c, -1.0, 0.1); }, "t_end must be finite");
  expect_invalid([&] { (void)step_response(c, INFINITY, 0.1); }, "t_end");
  expect_invalid([&] { (void)step_response(d, 1.0, 0.05); }, "must be the sample period sys.Ts");
  // 2e6 samples x 60 outputs = 1.2e8 stored values > 1e8 (checked before allocating)
  const StateSpace wide{M1(-1), M1(1), MatrixXd::Ones(60, 1), MatrixXd::Zero(60, 1), 0};
  expect_invalid([&] { (void)step_response(wide, 2e6 - 1, 1.0); }, "1e+08");
  // simulate
  expect_invalid([&] { (void)simulate(c, MatrixXd::Zero(1, 5), VectorXd()); },
                 "simulate: discrete_sys is continuous");
  expect_invalid([&] { (void)simulate(d, MatrixXd::Zero(2, 5), VectorXd()); }, "simulate: u has 2 rows");
  expect_invalid([&] { (void)simulate(d, MatrixXd::Zero(1, 5), VectorXd::Zero(3)); },
                 "simulate: x0 has 3 entries");
  MatrixXd u = MatrixXd::Zero(1, 5);
  u(0, 3) = NAN;
  expect_invalid([&] { (void)simulate(d, u, VectorXd()); }, "simulate: u has a non-finite entry");
  StateSpace bad = d;
  bad.C = MatrixXd::Ones(1, 2);
  expect_invalid([&] { (void)simulate(bad, MatrixXd::Zero(1, 5), VectorXd()); }, "discrete_sys.C");
  // a million samples are fine (well under the limits)
  const StateSpace many{M1(0.5), M1(1), MatrixXd::Ones(2, 1), MatrixXd::Zero(2, 1), 0.001};
  const MatrixXd y = simulate(many, MatrixXd::Ones(1, 1000000), VectorXd());
  EXPECT_EQ(y.cols(), 1000000);
  EXPECT_NEAR(y(1, 999999), 2.0, 1e-12);  // 1/(1 − 0.5)
}

}  // namespace test_lti_time_response
}  // namespace flexlab
