// D-scale fit (control/robust/dscale_fit.h, SLICOT SB10YD) against independent oracles:
// magnitudes of known stable minimum-phase systems (built with transfer_function,
// evaluated by a dense complex LU, tests/control/lti_fixtures.h tf_at), the same
// magnitudes from non-minimum-phase / unstable systems (|s − 1| = |s + 1| on jω), and
// μ-like piecewise-smooth noisy scalings. Poles and zeros are checked with Eigen's
// EigenSolver (zeros of a SISO system with D ≠ 0: eig(A − B D⁻¹ C)), not with
// control/eigenvalues.h.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "control/frequency_response.h"
#include "control/robust/dscale_fit.h"
#include "control/transfer_function.h"
#include "tests/control/lti_fixtures.h"

namespace flexlab {
namespace test_dscale_fit {

using cd = std::complex<double>;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using test::expect_invalid;
using test::tf_at;

VectorXd magnitudes(const StateSpace& sys, const VectorXd& w) {
  VectorXd m(w.size());
  for (Eigen::Index k = 0; k < w.size(); ++k) m(k) = std::abs(tf_at(sys, cd(0, w(k)))(0, 0));
  return m;
}

VectorXcd eig(const Eigen::MatrixXd& M) {
  if (M.rows() == 0) return VectorXcd(0);
  return Eigen::EigenSolver<Eigen::MatrixXd>(M, false).eigenvalues();
}

VectorXcd fit_poles(const StateSpace& s) { return eig(s.A); }
VectorXcd fit_zeros(const StateSpace& s) { return eig(s.A - s.B * s.C / s.D(0, 0)); }

double max_real(const VectorXcd& v) {
  double m = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < v.size(); ++i) m = std::max(m, v(i).real());
  return m;
}

/// max_k |  |D(jω_k)| / d_k − 1 |, D evaluated by dense LU.
double max_relative_error(const StateSpace& fit, const VectorXd& w, const VectorXd& d) {
  return (magnitudes(fit, w).array() / d.array() - 1).abs().maxCoeff();
}

/// max_k | log10|D(jω_k)| − log10 d_k |, D evaluated by dense LU.
double max_log10_error(const StateSpace& fit, const VectorXd& w, const VectorXd& d) {
  return (magnitudes(fit, w).array().log10() - d.array().log10()).abs().maxCoeff();
}

/// Distance from each true root to the nearest fitted root (largest over the true ones),
/// relative to the true root's modulus.
double root_match(const VectorXcd& fitted, const std::vector<cd>& truth) {
  double worst = 0;
  for (const cd& r : truth) {
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < fitted.size(); ++i) best = std::min(best, std::abs(fitted(i) - r));
    worst = std::max(worst, best / std::abs(r));
  }
  return worst;
}

void expect_stable_minimum_phase(const DScaleFit& f) {
  ASSERT_EQ(f.D.A.rows(), f.D.A.cols());
  ASSERT_EQ(f.D.D.rows(), 1);
  ASSERT_EQ(f.D.D.cols(), 1);
  EXPECT_EQ(f.D.Ts, 0.0);
  EXPECT_GT(f.D.D(0, 0), 0.0);  // D(∞) > 0, so D⁻¹ is proper
  if (num_states(f.D) == 0) return;
  EXPECT_LT(max_real(fit_poles(f.D)), 0.0) << "poles\n" << fit_poles(f.D);
  EXPECT_LT(max_real(fit_zeros(f.D)), 0.0) << "zeros\n" << fit_zeros(f.D);
}

const VectorXd kGrid = logspace(-2, 3, 150);

struct Case {
  const char* name;
  StateSpace sys;
  int order;
  std::vector<cd> poles, zeros;
};

void check_true_order_fit(const Case& c, double rel_tol, double root_tol) {
  SCOPED_TRACE(c.name);
  const VectorXd d = magnitudes(c.sys, kGrid);
  const DScaleFit f = fit_dscale(kGrid, d, c.order);
  EXPECT_EQ(num_states(f.D), c.order);
  expect_stable_minimum_phase(f);
  const double rel = max_relative_error(f.D, kGrid, d);
  EXPECT_LT(rel, rel_tol);
  EXPECT_NEAR(f.max_log_error, max_log10_error(f.D, kGrid, d), 1e-9);
  const double pm = root_match(fit_poles(f.D), c.poles), zm = root_match(fit_zeros(f.D), c.zeros);
  EXPECT_LT(pm, root_tol);
  EXPECT_LT(zm, root_tol);
  std::printf("[ %s ] order %d: max |D|/d - 1 = %.2e, max log10 err = %.2e, poles %.1e, zeros %.1e\n",
              c.name, c.order, rel, f.max_log_error, pm, zm);
}

// --- 1. stable minimum-phase data at the true order --------------------------------------

TEST(DScaleFit, FirstOrderLeadAtTrueOrder) {
  check_true_order_fit({"(s+1)/(s+10)", transfer_function({1, 1}, {1, 10}), 1, {-10.0}, {-1.0}},
                       1e-2, 5e-3);
}

TEST(DScaleFit, SecondOrderComplexPolesAndZerosAtTrueOrder) {
  // zeros −0.4 ± 1.96j (ζ = 0.2, ω = 2), poles −1.5 ± 4.77j (ζ = 0.3, ω = 5)
  const double zi = std::sqrt(4 - 0.16), pi = std::sqrt(25 - 2.25);
  check_true_order_fit({"(s^2+0.8s+4)/(s^2+3s+25)", transfer_function({1, 0.8, 4}, {1, 3, 25}), 2,
                        {cd(-1.5, pi), cd(-1.5, -pi)}, {cd(-0.4, zi), cd(-0.4, -zi)}},
                       1e-2, 5e-3);
}

TEST(DScaleFit, TypicalDScaleShapeAtTrueOrder) {
  // 0.2 (s+0.5)(s+20)/((s+2)(s+5)): 0.2 at DC and at ∞, a bump to ≈ 0.6 near 3 rad/s
  std::vector<double> num = poly_from_roots({-0.5, -20});
  for (double& a : num) a *= 0.2;
  check_true_order_fit({"0.2(s+0.5)(s+20)/((s+2)(s+5))",
                        transfer_function(num, poly_from_roots({-2, -5})), 2, {-2.0, -5.0},
                        {-0.5, -20.0}},
                       1e-2, 5e-3);
}

// --- 2. same magnitude from a non-minimum-phase or unstable system -----------------------

TEST(DScaleFit, NonMinimumPhaseDataGiveTheMinimumPhaseFit) {
  // |(jω − 1)/(jω + 10)| = |(jω + 1)/(jω + 10)|
  check_true_order_fit({"(s-1)/(s+10)", transfer_function({1, -1}, {1, 10}), 1, {-10.0}, {-1.0}},
                       1e-2, 5e-3);
}

TEST(DScaleFit, UnstableNonMinimumPhaseDataGiveTheStableMinimumPhaseFit) {
  // (s−0.5)(s+20)/((s−2)(s+5)) has the magnitude of the D-scale shape / 0.2
  check_true_order_fit({"(s-0.5)(s+20)/((s-2)(s+5))",
                        transfer_function(poly_from_roots({0.5, -20}), poly_from_roots({2, -5})), 2,
                        {-2.0, -5.0}, {-0.5, -20.0}},
                       1e-2, 5e-3);
}

TEST(DScaleFit, AllPassFactorIsInvisible) {
  // (s²+0.8s+4)/(s²+3s+25) · (s−3)/(s+3): order 3 data whose magnitude is order 2
  const StateSpace g = transfer_function({1, 0.8 - 3, 4 - 2.4, -12}, {1, 6, 34, 75});
  const VectorXd d = magnitudes(g, kGrid);
  const DScaleFit f = fit_dscale(kGrid, d, 2);
  expect_stable_minimum_phase(f);
  EXPECT_LT(max_relative_error(f.D, kGrid, d), 1e-2);
}

// --- 3. μ-like piecewise-smooth, noisy scalings ------------------------------------------

/// A μ-like D-scale: flat 0.3 below 0.1 rad/s, rising log-linearly to 4 at 5 rad/s, a
/// bump near the 20 rad/s mode, flat 1.5 above 200 rad/s (joined linearly in log), times
/// ±`noise` multiplicative (uniform in log) seeded noise.
VectorXd mu_like(const VectorXd& w, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::vector<double> lw = {-1, std::log10(5.0), std::log10(20.0), std::log10(200.0)};
  const std::vector<double> ld = {std::log10(0.3), std::log10(4.0), std::log10(6.0), std::log10(1.5)};
  VectorXd d(w.size());
  for (Eigen::Index k = 0; k < w.size(); ++k) {
    const double x = std::log10(w(k));
    double y;
    if (x <= lw.front()) {
      y = ld.front();
    } else if (x >= lw.back()) {
      y = ld.back();
    } else {
      std::size_t i = 0;
      while (x > lw[i + 1]) ++i;
      y = ld[i] + (ld[i + 1] - ld[i]) * (x - lw[i]) / (lw[i + 1] - lw[i]);
    }
    d(k) = std::pow(10.0, y) * std::pow(10.0, noise * u(rng));
  }
  return d;
}

TEST(DScaleFit, MuLikeNoisyScalingOrdersTwoAndFour) {
  const VectorXd w = logspace(-2, 3, 120);
  for (unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const VectorXd d = mu_like(w, 0.02, seed);  // ±4.7 % noise
    const DScaleFit f2 = fit_dscale(w, d, 2), f4 = fit_dscale(w, d, 4);
    expect_stable_minimum_phase(f2);
    expect_stable_minimum_phase(f4);
    EXPECT_LE(num_states(f2.D), 2);
    EXPECT_LE(num_states(f4.D), 4);
    const double e2 = max_log10_error(f2.D, w, d), e4 = max_log10_error(f4.D, w, d);
    EXPECT_NEAR(f2.max_log_error, e2, 1e-9);
    EXPECT_NEAR(f4.max_log_error, e4, 1e-9);
    // The data span log10(6/0.3) = 1.3 decades and carry ±0.02 decade of noise; order 2
    // follows them to ~0.11 decade (the corners of the piecewise shape), order 4 to ~0.055.
    EXPECT_LT(e2, 0.2);
    EXPECT_LE(e4, e2);
    std::printf("[ mu-like seed %u ] order 2 (n=%ld): max log10 err %.3f; order 4 (n=%ld): %.3f\n", seed,
                static_cast<long>(num_states(f2.D)), e2, static_cast<long>(num_states(f4.D)), e4);
  }
}

// --- order 0, units, grid extremes ----------------------------------------------------------

TEST(DScaleFit, OrderZeroIsTheLogMinimaxConstant) {
  // 0.3 on the first 50 points, 6 on the last 50, log-linear in between: the constant c
  // minimizing max_k |log10 c − log10 d_k| is √(0.3·6), with error ½·log10(6/0.3).
  VectorXd d(kGrid.size());
  for (Eigen::Index k = 0; k < d.size(); ++k) {
    const double t = std::clamp((k - 49) / 51.0, 0.0, 1.0);
    d(k) = 0.3 * std::pow(6.0 / 0.3, t);
  }
  const DScaleFit f = fit_dscale(kGrid, d, 0);
  EXPECT_EQ(num_states(f.D), 0);
  EXPECT_NEAR(f.D.D(0, 0), std::sqrt(0.3 * 6.0), 1e-12);
  EXPECT_NEAR(f.max_log_error, 0.5 * std::log10(6.0 / 0.3), 1e-12);
  for (double factor : {0.999, 1.001}) {
    const StateSpace other = static_gain(f.D.D * factor);
    EXPECT_GT(max_log10_error(other, kGrid, d), f.max_log_error);
  }
}

TEST(DScaleFit, ConstantDataAreFittedExactlyAtAnyOrder) {
  const VectorXd d = VectorXd::Constant(kGrid.size(), 2.5);
  for (int order : {0, 1, 3}) {
    SCOPED_TRACE(order);
    const DScaleFit f = fit_dscale(kGrid, d, order);
    EXPECT_LE(num_states(f.D), order);  // SB10YD's minimal realization may drop states
    expect_stable_minimum_phase(f);
    EXPECT_LT(max_relative_error(f.D, kGrid, d), 1e-6);
    std::printf("[ constant data ] order %d -> %ld states\n", order, static_cast<long>(num_states(f.D)));
  }
}

TEST(DScaleFit, FrequencyUnitDoesNotMatter) {
  // The first-order lead at 1e-3 … 1e-2 rad/s on 1e-5 … 1 rad/s, and at 1e3 … 1e4 on
  // 1e1 … 1e6: the same shape in other units.
  for (double scale : {1e-3, 1e3}) {
    SCOPED_TRACE(scale);
    const StateSpace g = transfer_function({1, scale}, {1, 10 * scale});
    const VectorXd w = kGrid * scale;
    const VectorXd d = magnitudes(g, w);
    const DScaleFit f = fit_dscale(w, d, 1);
    expect_stable_minimum_phase(f);
    EXPECT_LT(max_relative_error(f.D, w, d), 1e-2);
    EXPECT_LT(root_match(fit_poles(f.D), {-10 * scale}), 5e-3);
    EXPECT_LT(root_match(fit_zeros(f.D), {-scale}), 5e-3);
  }
}

TEST(DScaleFit, FewestPointsAccepted) {
  const VectorXd w = logspace(-1, 2, 4);  // 2·order + 2 for order 1
  const VectorXd d = magnitudes(transfer_function({1, 1}, {1, 10}), w);
  const DScaleFit f = fit_dscale(w, d, 1);
  expect_stable_minimum_phase(f);
  EXPECT_NEAR(f.max_log_error, max_log10_error(f.D, w, d), 1e-9);
  std::printf("[ 4 points, order 1 ] max log10 err %.3f\n", f.max_log_error);
}

// --- 4. bad input -------------------------------------------------------------------------

TEST(DScaleFit, RejectsBadInput) {
  const VectorXd w = logspace(-2, 3, 20);
  const VectorXd d = VectorXd::Ones(20);
  auto with = [](VectorXd v, Eigen::Index k, double x) {
    v(k) = x;
    return v;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_invalid([&] { fit_dscale(w, with(d, 3, 0.0), 2); }, "fit_dscale: d[3]");
  expect_invalid([&] { fit_dscale(w, with(d, 4, -1.0), 2); }, "fit_dscale: d[4]");
  expect_invalid([&] { fit_dscale(w, with(d, 5, nan), 2); }, "fit_dscale: d[5]");
  expect_invalid([&] { fit_dscale(w, with(d, 6, inf), 2); }, "fit_dscale: d[6]");
  expect_invalid([&] { fit_dscale(with(w, 7, w(6)), d, 2); }, "fit_dscale: omega[7]");
  expect_invalid([&] { fit_dscale(with(w, 7, w(5)), d, 2); }, "fit_dscale: omega[7]");
  expect_invalid([&] { fit_dscale(with(w, 0, 0.0), d, 2); }, "fit_dscale: omega[0]");
  expect_invalid([&] { fit_dscale(with(w, 0, -1.0), d, 2); }, "fit_dscale: omega[0]");
  expect_invalid([&] { fit_dscale(with(w, 8, nan), d, 2); }, "fit_dscale: omega[8]");
  expect_invalid([&] { fit_dscale(with(w, 19, inf), d, 2); }, "fit_dscale: omega[19]");
  expect_invalid([&] { fit_dscale(w, VectorXd::Ones(19), 2); }, "fit_dscale: d: has 19 entries");
  expect_invalid([&] { fit_dscale(w, d, -1); }, "fit_dscale: order");
  expect_invalid([&] { fit_dscale(w, d, 21); }, "fit_dscale: order");
  expect_invalid([&] { fit_dscale(w, d, 10); }, "fit_dscale: omega: 20 points");  // needs 22
  expect_invalid([&] { fit_dscale(w.head(1), d.head(1), 0); }, "fit_dscale: omega: 1 points");
  expect_invalid([&] { fit_dscale(VectorXd(0), VectorXd(0), 0); }, "fit_dscale: omega: 0 points");
  expect_invalid([&] { fit_dscale(logspace(-2, 3, 100001), VectorXd::Ones(100001), 2); },
                 "fit_dscale: omega: 100001 points");
  EXPECT_NO_THROW(fit_dscale(w, d, 9));  // 20 = 2·9 + 2
  EXPECT_NO_THROW(fit_dscale(w.head(2), d.head(2), 0));
}

}  // namespace test_dscale_fit
}  // namespace flexlab
