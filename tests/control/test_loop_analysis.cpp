// The loop analysis (control/loop_analysis.h) against closed forms, and the laws that
// controllers claim (Controller::linear_law) against the controllers' own update().
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "control/frequency_response.h"
#include "control/loop_analysis.h"
#include "control/lti_controller.h"
#include "control/discrete_kalman.h"
#include "control/pid.h"
#include "control/state_feedback.h"

namespace flexlab {
namespace test_loop_analysis {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// P(z) = b/(z(z − a)) (a first-order lag behind one period of delay) under u = −k y:
// L(z) = k b/(z(z − a)), closed loop z² − a z + k b = 0.
TEST(LoopAnalysis, ADelayedFirstOrderLoopHasItsClosedFormPolesAndMargins) {
  const double a = 0.9, b = 0.1, k = 2.0, Ts = 0.01;
  StateSpace P;
  P.Ts = Ts;
  P.A = (MatrixXd(2, 2) << a, b, 0, 0).finished();
  P.B = (MatrixXd(2, 1) << 0, 1).finished();
  P.C = (MatrixXd(1, 2) << 1, 0).finished();
  P.D = MatrixXd::Zero(1, 1);
  StateSpace K;
  K.Ts = Ts;
  K.A = MatrixXd::Zero(0, 0);
  K.B = MatrixXd::Zero(0, 1);
  K.C = MatrixXd::Zero(1, 0);
  K.D = MatrixXd::Constant(1, 1, -k);
  const VectorXd omegas = logspace(-1, std::log10(0.999 * kPi / Ts), 3000);
  const LoopAnalysis r = analyse_loop(P, K, omegas);

  // z² − 0.9 z + 0.2 = (z − 0.5)(z − 0.4)
  ASSERT_EQ(r.poles.size(), 2);
  std::vector<double> re = {r.poles[0].real(), r.poles[1].real()};
  std::sort(re.begin(), re.end());
  EXPECT_NEAR(re[0], 0.4, 1e-12);
  EXPECT_NEAR(re[1], 0.5, 1e-12);
  EXPECT_EQ(r.unstable, 0);

  const auto L = [&](double w) {
    const cd z = std::exp(cd(0, w * Ts));
    return k * b / (z * (z - a));
  };
  // Gain crossover: |z − a| = k b on |z| = 1, cos θ = (1 + a² − k²b²)/(2a).
  const double wc = std::acos((1 + a * a - k * k * b * b) / (2 * a)) / Ts;
  const double pm = 180 + std::arg(L(wc)) * 180 / kPi;
  EXPECT_NEAR(r.gain_crossover, wc, 1e-3 * wc);
  EXPECT_NEAR(r.phase_margin_deg, pm, 0.05);
  // Phase crossover: arg L = −π, by bisection on the closed form.
  double lo = 1.0, hi = 0.999 * kPi / Ts;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double phase = -mid * Ts - std::arg(std::exp(cd(0, mid * Ts)) - a);  // continuous in ω here
    (phase > -kPi ? lo : hi) = mid;
  }
  const double gm = -20 * std::log10(std::abs(L(lo)));
  EXPECT_NEAR(r.phase_crossover, lo, 1e-3 * lo);
  EXPECT_NEAR(r.gain_margin_db, gm, 0.01);
  std::printf("closed form: wc %.4f rad/s, PM %.3f deg, w180 %.3f rad/s, GM %.3f dB; analysis: %.4f, %.3f, %.3f, %.3f\n",
              wc, pm, lo, gm, r.gain_crossover, r.phase_margin_deg, r.phase_crossover, r.gain_margin_db);
  // A gain 1.5× beyond the margin's: unstable.
  K.D(0, 0) = -k * std::pow(10, gm / 20) * 1.5;
  EXPECT_GT(analyse_loop(P, K, omegas).unstable, 0);
}

TEST(LoopAnalysis, BadShapesAreRefusedByName) {
  StateSpace P;
  P.Ts = 0;
  P.A = MatrixXd::Zero(1, 1);
  P.B = MatrixXd::Ones(1, 1);
  P.C = MatrixXd::Ones(1, 1);
  P.D = MatrixXd::Zero(1, 1);
  StateSpace K = P;
  EXPECT_THROW(analyse_loop(P, K, VectorXd::Ones(1)), std::invalid_argument);
  P.Ts = K.Ts = 0.01;
  try {
    analyse_loop(P, K, VectorXd::Constant(1, 1000.0));  // beyond π/Ts = 314 rad/s
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("omegas[0]"), std::string::npos) << e.what();
  }
}

// The state-space law and the controller, fed the same measurements from rest (y₀ = 0).
template <class Ctrl>
void expect_same_commands(Ctrl& c, const StateSpace& law, int ny, int my, double Ts, const VectorXd& reference) {
  std::mt19937 g(11);
  std::normal_distribution<double> d(0, 0.01);
  VectorXd xk = VectorXd::Zero(law.A.rows()), y = VectorXd::Zero(ny);
  c.reset(0.0);
  double worst = 0, scale = 0;
  for (int k = 0; k < 400; ++k) {
    if (k > 0) y[my] = d(g);
    const double u = c.update(k * Ts, y, reference)[0];
    const double u_law = (law.C * xk + law.D * y)(0);
    xk = law.A * xk + law.B * y;
    worst = std::max(worst, std::abs(u - u_law));
    scale = std::max(scale, std::abs(u));
  }
  EXPECT_LT(worst, 1e-12 * (1 + scale)) << "largest |u| " << scale;
}

TEST(LoopAnalysis, APidsLawIsWhatItsUpdateDoes) {
  const double Ts = 1e-3;
  for (auto disc : {PidDiscretization::backward_euler, PidDiscretization::tustin}) {
    for (auto on : {PidDerivativeOn::measurement, PidDerivativeOn::error}) {
      PidParams p;
      p.kp = 120;
      p.ki = 300;
      p.kd = 4;
      p.n = 8;
      p.discretization = disc;
      p.derivative_on = on;
      p.measurement_index = 2;
      PidController c(p);
      const auto law = c.linear_law(Ts, 4);
      ASSERT_TRUE(law.has_value());
      expect_same_commands(c, *law, 4, 2, Ts, VectorXd());
    }
  }
}

TEST(LoopAnalysis, APidWithMeasurementFiltersLawIsWhatItsUpdateDoes) {
  const double Ts = 1e-3;
  PidParams p;
  p.kp = 39;
  p.ki = 25;
  p.kd = 3.5;
  p.tf = 1e-3;
  p.measurement_index = 1;
  p.Ts = Ts;
  p.filters = {{PidFilter::Kind::low_pass, 700, 0.5, 0}, {PidFilter::Kind::notch, 163, 0.3, 0.1}};
  PidController c(p);
  const auto law = c.linear_law(Ts, 3);
  ASSERT_TRUE(law.has_value());
  EXPECT_EQ(law->A.rows(), 3 + 2 * 2);
  expect_same_commands(c, *law, 3, 1, Ts, VectorXd());
  EXPECT_FALSE(c.linear_law(2e-3, 3).has_value());  // the filters' period is 1 ms
  // Filters refused by name: above Nyquist, no period, a notch deeper than 0 … 1.
  for (auto [bad, field] : {std::pair{PidFilter{PidFilter::Kind::low_pass, 4000, 0.5, 0}, "pid.filters[0].omega"},
                            std::pair{PidFilter{PidFilter::Kind::notch, 100, 0.5, 2}, "pid.filters[0].depth"},
                            std::pair{PidFilter{PidFilter::Kind::low_pass, 100, 0, 0}, "pid.filters[0].zeta"}}) {
    PidParams q = p;
    q.filters = {bad};
    try {
      PidController x(q);
      ADD_FAILURE() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field, 0), 0u) << e.what();
    }
  }
  PidParams no_ts = p;
  no_ts.Ts = 0;
  EXPECT_THROW(PidController{no_ts}, std::invalid_argument);
}

TEST(LoopAnalysis, AnLtiControllersLawIsWhatItsUpdateDoes) {
  const double Ts = 1e-3;
  std::mt19937 g(5);
  std::normal_distribution<double> d;
  LtiControllerConfig cfg;
  cfg.K.Ts = Ts;
  cfg.K.A = MatrixXd::NullaryExpr(3, 3, [&] { return 0.3 * d(g); });
  cfg.K.B = MatrixXd::NullaryExpr(3, 2, [&] { return d(g); });
  cfg.K.C = MatrixXd::NullaryExpr(1, 3, [&] { return d(g); });
  cfg.K.D = MatrixXd::NullaryExpr(1, 2, [&] { return d(g); });
  cfg.measurement = {1, 3};
  cfg.reference_map = MatrixXd::Zero(2, 1);
  cfg.u0 = VectorXd::Zero(1);
  cfg.u_min = VectorXd::Constant(1, -1e300);
  cfg.u_max = VectorXd::Constant(1, 1e300);
  LtiController c(cfg);
  const auto law = c.linear_law(Ts, 4);
  ASSERT_TRUE(law.has_value());
  // one measurement moves at a time in expect_same_commands: check both
  expect_same_commands(c, *law, 4, 1, Ts, VectorXd::Zero(1));
  expect_same_commands(c, *law, 4, 3, Ts, VectorXd::Zero(1));
  EXPECT_FALSE(c.linear_law(2e-3, 4).has_value());  // designed for another period
}

TEST(LoopAnalysis, AnLqgsLawIsWhatItsUpdateDoes) {
  // A random stable 4-state plant, two measurements, a Kalman filter and a gain.
  const double Ts = 1e-3;
  std::mt19937 g(8);
  std::normal_distribution<double> d;
  DiscreteKalmanParams kp;
  kp.A = 0.9 * MatrixXd::Identity(4, 4) + 0.05 * MatrixXd::NullaryExpr(4, 4, [&] { return d(g); });
  kp.B = MatrixXd::NullaryExpr(4, 1, [&] { return d(g); });
  kp.C = MatrixXd::NullaryExpr(2, 4, [&] { return d(g); });
  kp.Qd = MatrixXd::Identity(4, 4);
  kp.Rd = 0.1 * MatrixXd::Identity(2, 2);
  kp.x_e = VectorXd::Zero(4);
  kp.u_e = VectorXd::Zero(1);
  kp.y_e = VectorXd::Zero(2);
  kp.Ts = Ts;
  StateFeedbackParams p;
  p.K = MatrixXd::NullaryExpr(1, 4, [&] { return 0.3 * d(g); });
  p.x_e = VectorXd::Zero(4);
  p.u_e = VectorXd::Zero(1);
  p.r_e = VectorXd::Zero(1);
  p.Nx = MatrixXd::Zero(4, 1);
  p.Nu = MatrixXd::Zero(1, 1);
  p.estimator = std::make_shared<DiscreteKalmanFilter>(kp);
  StateFeedbackController c(p);
  const auto law = c.linear_law(Ts, 2);
  ASSERT_TRUE(law.has_value());
  EXPECT_EQ(law->A.rows(), 4);
  // the controller's update() runs filtered → u → the filter's time update with that u
  std::mt19937 gy(12);
  VectorXd xk = VectorXd::Zero(4), y = VectorXd::Zero(2);
  c.reset(0.0);
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    const VectorXd& u = c.update(k * Ts, y, VectorXd::Zero(1));
    const double u_law = (law->C * xk + law->D * y)(0);
    worst = std::max(worst, std::abs(u[0] - u_law));
    xk = law->A * xk + law->B * y;
    y = VectorXd::NullaryExpr(2, [&] { return 0.01 * d(gy); });
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_FALSE(c.linear_law(2e-3, 2).has_value());  // the filter's period is not 2 ms
}

}  // namespace test_loop_analysis
}  // namespace flexlab
