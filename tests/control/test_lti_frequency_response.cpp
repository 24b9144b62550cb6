// frequency_response (SLICOT TB05AD) against independent evaluations: the analytic
// |G(jω)| and phase of a second-order system, C(zI − A)⁻¹B + D by a dense complex LU
// for random continuous and discrete MIMO systems with D ≠ 0, the stiff structure's
// modal sum; Bode unwrapping against −4·atan(ω) for 1/(s+1)⁴; logspace; poles on the
// frequency axis and argument errors.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/frequency_response.h"
#include "control/interconnect.h"
#include "lti_fixtures.h"

namespace flexlab {
namespace test_lti_frequency_response {

using test::M1;
using test::expect_invalid;
using test::tf_at;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr double kDeg = 180.0 / std::numbers::pi;

/// A random stable system: A = −(shifted) with eigenvalues in Re < 0.
StateSpace random_system(int n, int m, int p, double Ts, unsigned seed) {
  std::mt19937 rng(seed);
  MatrixXd A = test::randn(n, n, rng);
  if (Ts > 0) {
    A *= 0.9 / A.operatorNorm();  // |z| < 1
  } else {
    A -= (A.operatorNorm() + 0.5) * MatrixXd::Identity(n, n);
  }
  return StateSpace{A, test::randn(n, m, rng), test::randn(p, n, rng), test::randn(p, m, rng), Ts};
}

TEST(LtiFrequencyResponse, SecondOrderAnalyticMagnitudeAndPhase) {
  const double wn = 5, zeta = 0.05;
  const StateSpace s{(MatrixXd(2, 2) << 0, 1, -wn * wn, -2 * zeta * wn).finished(),
                     (MatrixXd(2, 1) << 0, wn * wn).finished(), (MatrixXd(1, 2) << 1, 0).finished(),
                     M1(0), 0};
  const VectorXd w = (VectorXd(6) << 0.01, 1, 4.9, 5, 5.1, 100).finished();
  const std::vector<MatrixXcd> G = frequency_response(s, w);
  const Bode b = bode(s, 0, 0, w);
  ASSERT_EQ(G.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    const double x = wn * wn - w(i) * w(i), y = 2 * zeta * wn * w(i);
    const double mag = wn * wn / std::hypot(x, y);
    const double ph = -std::atan2(y, x);  // in (−π, 0)
    EXPECT_NEAR(std::abs(G[i](0, 0)), mag, 1e-13 * mag) << w(i);
    EXPECT_NEAR(std::arg(G[i](0, 0)), ph, 1e-13) << w(i);
    EXPECT_NEAR(b.magnitude_db(i), 20 * std::log10(mag), 1e-12) << w(i);
    EXPECT_NEAR(b.phase_deg(i), ph * kDeg, 1e-11) << w(i);
  }
  EXPECT_NEAR(b.phase_deg(3), -90.0, 1e-12);  // at ωn
  EXPECT_NEAR(std::abs(frequency_response(s, 5.0)(0, 0)), 1 / (2 * zeta), 1e-12);  // single ω
}

TEST(LtiFrequencyResponse, ContinuousMimoAgainstComplexLu) {
  const StateSpace s = random_system(7, 3, 2, 0, 17);
  const VectorXd w = (VectorXd(5) << -3, 0, 0.2, 4, 300).finished();  // any sign
  const std::vector<MatrixXcd> G = frequency_response(s, w);
  for (int i = 0; i < w.size(); ++i) {
    const MatrixXcd ref = tf_at(s, cd(0, w(i)));
    EXPECT_LT((G[i] - ref).norm(), 1e-12 * ref.norm()) << w(i);
    EXPECT_EQ(G[i].rows(), 2);
    EXPECT_EQ(G[i].cols(), 3);
  }
  // far above the bandwidth only D remains
  const MatrixXcd hi = frequency_response(s, 1e9);
  EXPECT_LT((hi - s.D.cast<cd>()).norm(), 1e-6 * s.D.norm());
}

TEST(LtiFrequencyResponse, DiscreteMimoAgainstComplexLuWithFeedthrough) {
  const double Ts = 0.01;
  const StateSpace s = random_system(6, 2, 3, Ts, 23);
  ASSERT_GT(s.D.cwiseAbs().minCoeff(), 0);
  const VectorXd w = (VectorXd(5) << 0, 1, 50, std::numbers::pi / Ts, 700).finished();
  const std::vector<MatrixXcd> G = frequency_response(s, w);
  for (int i = 0; i < w.size(); ++i) {
    const MatrixXcd ref = tf_at(s, std::polar(1.0, w(i) * Ts));
    EXPECT_LT((G[i] - ref).norm(), 1e-12 * ref.norm()) << w(i);
  }
  // periodic in ω with period 2π/Ts
  const MatrixXcd a = frequency_response(s, 30.0), b = frequency_response(s, 30.0 + 2 * std::numbers::pi / Ts);
  EXPECT_LT((a - b).norm(), 1e-10 * a.norm());
}

TEST(LtiFrequencyResponse, StiffStructureAgainstModalSum) {
  // G(jω) = H Φ diag(1/(ω_k² − ω² + 2jζω_kω)) Φᵀ f, entries of A up to 1e10.
  // In physical coordinates the slow modes are only defined to δ(ω_k²) ≈ ε·ω_max²
  // (K = Φ diag(ω²) Φᵀ rounded to doubles, and any backward-stable solver perturbs A
  // by as much), so near the lightly damped resonances at 0.1 … 10 rad/s no method
  // on A can beat the first-order bound Σ_k |r_k| δ/|den_k|² (r_k the modal residue);
  // away from them the error must be tiny.
  const unsigned seed = 13;
  const double zeta = 0.01, eps = std::numeric_limits<double>::epsilon();
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, zeta, seed);
  const MatrixXd& Phi = s.Phi;
  const VectorXd bm = Phi.transpose() * s.B.bottomRows(25);
  const MatrixXd HPhi = s.H.leftCols(25) * Phi;
  const StateSpace sys{s.A, s.B, s.H, (MatrixXd(2, 1) << 1e-3, -2e-3).finished(), 0};
  const VectorXd w = logspace(-2, 6, 161);  // hits every mode exactly (0.25 decade apart)
  const std::vector<MatrixXcd> G = frequency_response(sys, w);
  const double delta = eps * s.omega.maxCoeff() * s.omega.maxCoeff();
  double worst_ratio = 0;
  for (int i = 0; i < w.size(); ++i) {
    Eigen::VectorXcd q(25);
    double bound = 0;
    for (int k = 0; k < 25; ++k) {
      const double wk = s.omega(k);
      const cd den(wk * wk - w(i) * w(i), 2 * zeta * wk * w(i));
      q(k) = bm(k) / den;
      bound += HPhi.col(k).norm() * std::abs(bm(k)) * delta / std::norm(den);
    }
    const Eigen::VectorXcd ref = HPhi.cast<cd>() * q + sys.D.cast<cd>();
    const double err = (G[i].col(0) - ref).norm();
    bound += 1e-12 * ref.norm();
    EXPECT_LT(err, bound) << w(i);
    worst_ratio = std::max(worst_ratio, err / bound);
    if (w(i) >= 1e3) {
      EXPECT_LT(err, 1e-10 * ref.norm()) << w(i);
    }
  }
  EXPECT_LT(worst_ratio, 0.5);  // well inside the bound, not just at it
}

TEST(LtiFrequencyResponse, BodePhaseIsUnwrapped) {
  // 1/(s + 1)⁴: phase −4·atan(ω) runs continuously from 0 to −360°.
  MatrixXd A = -MatrixXd::Identity(4, 4);
  for (int i = 0; i < 3; ++i) A(i + 1, i) = 1;  // chain of four first-order lags
  MatrixXd B = MatrixXd::Zero(4, 1), C = MatrixXd::Zero(1, 4);
  B(0, 0) = 1;
  C(0, 3) = 1;
  const StateSpace s{A, B, C, M1(0), 0};
  const VectorXd w = logspace(-2, 3, 300);
  const Bode b = bode(s, 0, 0, w);
  ASSERT_EQ(b.omega.size(), 300);
  for (int i = 0; i < w.size(); ++i) {
    EXPECT_NEAR(b.phase_deg(i), -4 * std::atan(w(i)) * kDeg, 1e-9) << w(i);
    EXPECT_NEAR(b.magnitude_db(i), -40 * std::log10(1 + w(i) * w(i)), 1e-9) << w(i);  // |G| = (1+ω²)^-2
  }
  EXPECT_LT(b.phase_deg(299), -359);
  // MIMO pair selection: output 1 of a 2-output system
  const StateSpace two{A, B, (MatrixXd(2, 4) << 0, 0, 0, 1, 1, 0, 0, 0).finished(),
                       MatrixXd::Zero(2, 1), 0};
  const Bode b1 = bode(two, 1, 0, w);
  for (int i = 0; i < w.size(); i += 37) EXPECT_NEAR(b1.phase_deg(i), -std::atan(w(i)) * kDeg, 1e-9);
}

// (s² + 2ζ_n w_n s + w_n²)/(s² + 2ζ_d w_d s + w_d²), one second-order section
// (controllable form of the strictly proper part, D = 1); ζ_n < 0 is a zero pair in
// the right half plane.
StateSpace section(double wn, double zn, double wd, double zd) {
  const double a1 = 2 * zd * wd, a0 = wd * wd, b1 = 2 * zn * wn - a1, b0 = wn * wn - a0;
  return StateSpace{(MatrixXd(2, 2) << 0, 1, -a0, -a1).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                    (MatrixXd(1, 2) << b0, b1).finished(), M1(1), 0};
}
// arg of (w0² − ω² + j2ζw0ω), continuous in ω from 0 (ω ≪ w0) to ±180° (ω ≫ w0).
double pair_phase_deg(double w0, double zeta, double w) {
  return std::atan2(2 * zeta * w0 * w, w0 * w0 - w * w) * kDeg;
}

TEST(LtiFrequencyResponse, BodePhaseFollowsLightlyDampedPairsTheGridStepsOver) {
  // Three cases of ζ = 1e-5 pairs between the points of a 600-point grid (a feature
  // ~2ζω wide, the grid's step 1.5 %): each turns the phase by exactly ±180° from one
  // point to the next, which the nearest branch cannot tell from ∓180°.
  const double z = 1e-5;
  const VectorXd w = logspace(0, 4, 600);
  struct Case {
    const char* what;
    std::vector<std::array<double, 4>> sections;  // w_n, ζ_n, w_d, ζ_d
  };
  const std::vector<Case> cases = {
      // collocated (interlacing zeros and poles): the phase must stay within 0…180°
      {"collocated", {{30.3, z, 52.7, z}, {410.1, z, 733.3, z}}},
      // two pole pairs, the zeros well damped and far away: −360° accumulates
      {"lag", {{9000, 0.7, 52.7, z}, {8000, 0.7, 733.3, z}}},
      // a right-half-plane zero pair: −180° at the zero, −180° at the pole
      {"non-minimum-phase", {{123.4, -z, 733.3, z}}}};
  for (const Case& c : cases) {
    // With a first-order lag 50/(s + 50) in series: its smooth −0.3° per grid step near
    // the pairs exceeds what a pair leaves at its neighbouring points (~0.08° each), so the
    // step from one point to the next is just over 180° the wrong way round.
    StateSpace sys{M1(-50), M1(50), M1(1), M1(0), 0};
    for (std::size_t i = 0; i < c.sections.size(); ++i)
      sys = series(sys, section(c.sections[i][0], c.sections[i][1], c.sections[i][2], c.sections[i][3]));
    const Bode b = bode(sys, 0, 0, w);
    for (int k = 0; k < w.size(); ++k) {
      double exact = -std::atan(w(k) / 50) * kDeg;
      for (const auto& q : c.sections) exact += pair_phase_deg(q[0], q[1], w(k)) - pair_phase_deg(q[2], q[3], w(k));
      ASSERT_NEAR(b.phase_deg(k), exact, 1e-6) << c.what << " at " << w(k) << " rad/s";
    }
  }
}

TEST(LtiFrequencyResponse, StaticGain) {
  const StateSpace g = static_gain((MatrixXd(2, 1) << 3, -0.5).finished());
  const MatrixXcd G = frequency_response(g, 10.0);
  EXPECT_EQ(G(0, 0), cd(3, 0));
  EXPECT_EQ(G(1, 0), cd(-0.5, 0));
  const Bode b = bode(g, 1, 0, (VectorXd(2) << 1, 2).finished());
  EXPECT_NEAR(b.phase_deg(0), 180.0, 1e-12);
  EXPECT_NEAR(b.magnitude_db(1), 20 * std::log10(0.5), 1e-12);
}

TEST(LtiFrequencyResponse, Logspace) {
  const VectorXd w = logspace(-1, 3, 5);
  ASSERT_EQ(w.size(), 5);
  const double expected[] = {0.1, 1, 10, 100, 1000};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w(i), expected[i], 1e-13 * expected[i]);
  EXPECT_EQ(w(4), 1000.0);
  EXPECT_EQ(logspace(2, 5, 1).size(), 1);
  EXPECT_EQ(logspace(2, 5, 1)(0), 100.0);
  expect_invalid([] { (void)logspace(0, 1, 0); }, "logspace: n must be");
  expect_invalid([] { (void)logspace(NAN, 1, 3); }, "logspace: lo_exp");
  expect_invalid([] { (void)logspace(0, INFINITY, 3); }, "logspace: hi_exp");
}

TEST(LtiFrequencyResponse, PolesOnTheAxisAndBadArguments) {
  const StateSpace integ{M1(0), M1(1), M1(1), M1(0), 0};
  expect_invalid([&] { (void)frequency_response(integ, 0.0); },
                 "frequency_response: omega = 0 rad/s");
  EXPECT_NEAR(std::abs(frequency_response(integ, 2.0)(0, 0)), 0.5, 1e-15);
  // undamped oscillator at ω = 3, and the discrete accumulator at ω = 0 (z = 1)
  const StateSpace osc{(MatrixXd(2, 2) << 0, 1, -9, 0).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                       (MatrixXd(1, 2) << 1, 0).finished(), M1(0), 0};
  expect_invalid([&] { (void)frequency_response(osc, (VectorXd(3) << 1, 3, 5).finished()); },
                 "omegas[1] = 3 rad/s");
  const StateSpace acc{M1(1), M1(1), M1(1), M1(0), 0.1};
  expect_invalid([&] { (void)frequency_response(acc, 0.0); }, "pole of sys");
  expect_invalid([&] { (void)frequency_response(integ, NAN); }, "omega must be finite");
  expect_invalid([&] { (void)frequency_response(integ, (VectorXd(2) << 1, INFINITY).finished()); },
                 "omegas[1] must be finite");
  const VectorXd w = (VectorXd(3) << 1, 2, 3).finished();
  expect_invalid([&] { (void)bode(integ, 1, 0, w); }, "bode: output = 1 is out of range");
  expect_invalid([&] { (void)bode(integ, 0, -1, w); }, "bode: input = -1 is out of range");
  expect_invalid([&] { (void)bode(integ, 0, 0, (VectorXd(3) << 1, 3, 2).finished()); },
                 "omegas must be strictly increasing");
  expect_invalid([&] { (void)bode(integ, 0, 0, (VectorXd(2) << 0, 3).finished()); },
                 "omegas[0] must be finite and > 0");
  expect_invalid([&] { (void)bode(integ, 0, 0, VectorXd()); }, "omegas is empty");
  StateSpace bad = integ;
  bad.Ts = -1;
  expect_invalid([&] { (void)frequency_response(bad, 1.0); }, "frequency_response: sys.Ts");
}

}  // namespace test_lti_frequency_response
}  // namespace flexlab
