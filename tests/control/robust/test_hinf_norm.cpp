// hinf_norm (SLICOT AB13DD) against independent oracles: the published AB13DD example
// (AB13DD.dat / .res), the analytic resonance peak of ω²/(s² + 2ζωs + ω²), poles on the
// imaginary axis and the unit circle (+inf), static gains (σ̄(D) by an eigen-solver),
// a peak at ω → ∞, all-pass systems, an unstable system's finite L∞ norm, and dense frequency sweeps
// (σ̄ of C(zI − A)⁻¹B + D by a dense complex LU, refined near the peaks) of random
// continuous and discrete MIMO systems and a lightly damped stiff structure; argument
// errors.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/robust/hinf_norm.h"
#include "tests/control/lti_fixtures.h"
#include "tests/control/robust/dense_sweep.h"

namespace flexlab {
namespace test_hinf_norm {

using test::dense_sweep;
using test::expect_invalid;
using test::gain_at;
using test::Sweep;
using test::M1;
using test::tf_at;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

StateSpace random_system(int n, int m, int p, double Ts, bool with_d, unsigned seed) {
  std::mt19937 rng(seed);
  MatrixXd A = test::randn(n, n, rng);
  if (Ts > 0) {
    A *= 0.95 / A.operatorNorm();  // |z| < 1
  } else {
    A -= (0.6 * A.operatorNorm()) * MatrixXd::Identity(n, n);
    // keep it stable: shift further if the random draw left a pole at Re ≥ −0.05
    const double re = Eigen::EigenSolver<MatrixXd>(A).eigenvalues().real().maxCoeff();
    if (re > -0.05) A -= (re + 0.05) * MatrixXd::Identity(n, n);
  }
  const MatrixXd D = with_d ? test::randn(p, m, rng) : MatrixXd::Zero(p, m);
  return StateSpace{A, test::randn(n, m, rng), test::randn(p, n, rng), D, Ts};
}

/// Sweep ≤ norm (the norm is the supremum), sweep ≈ norm (the peak is found), and the
/// norm is attained at the reported frequency.
void expect_matches_sweep(const StateSpace& s, const HinfNorm& h, const Sweep& sw, double tol) {
  ASSERT_TRUE(std::isfinite(h.norm));
  EXPECT_LE(sw.gain, h.norm * (1 + tol)) << "sweep peak at " << sw.omega;
  EXPECT_GE(sw.gain, h.norm * (1 - 1e-6)) << "sweep peak at " << sw.omega << ", norm at " << h.omega;
  ASSERT_TRUE(std::isfinite(h.omega));
  EXPECT_NEAR(gain_at(s, h.omega), h.norm, tol * h.norm) << h.omega;
}

TEST(HinfNorm, PublishedExampleAB13DD) {
  // AB13DD.dat (read row-wise by TAB13DD.f): N = 6, M = P = 1, FPEAK = (0, 1),
  // TOL = 1e-9, DICO = 'C', JOBE = 'I', EQUIL = 'N', JOBD = 'D' with D = 0.
  MatrixXd A(6, 6);
  A << 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,    //
      -0.5, -0.0002, 0.0, 0.0, 0.0, 0.0,  //
      0.0, 0.0, 0.0, 1.0, 0.0, 0.0,       //
      0.0, 0.0, -1.0, -0.00002, 0.0, 0.0,  //
      0.0, 0.0, 0.0, 0.0, 0.0, 1.0,       //
      0.0, 0.0, 0.0, 0.0, -2.0, -0.000002;
  const MatrixXd B = (MatrixXd(6, 1) << 1.0, 0.0, 1.0, 0.0, 1.0, 0.0).finished();
  const MatrixXd C = (MatrixXd(1, 6) << 1.0, 0.0, 1.0, 0.0, 1.0, 0.0).finished();
  const StateSpace s{A, B, C, M1(0.0), 0};
  // AB13DD.res: norm 0.5000000001D+06, peak frequency 0.1414213562D+01.
  for (double tol : {1e-9, 1e-10}) {
    const HinfNorm h = hinf_norm(s, tol);
    EXPECT_NEAR(h.norm, 0.5000000001e6, 0.5e-4) << tol;
    EXPECT_NEAR(h.omega, 0.1414213562e1, 0.5e-9) << tol;
  }
}

TEST(HinfNorm, SecondOrderAnalyticPeak) {
  const double wn = 5;
  for (double zeta : {0.005, 0.05, 0.2, 0.5, 0.7}) {
    const StateSpace s{(MatrixXd(2, 2) << 0, 1, -wn * wn, -2 * zeta * wn).finished(),
                       (MatrixXd(2, 1) << 0, wn * wn).finished(),
                       (MatrixXd(1, 2) << 1, 0).finished(), M1(0), 0};
    const HinfNorm h = hinf_norm(s);
    const double peak = 1 / (2 * zeta * std::sqrt(1 - zeta * zeta));
    const double w_peak = wn * std::sqrt(1 - 2 * zeta * zeta);
    EXPECT_NEAR(h.norm, peak, 1e-10 * peak) << zeta;
    // The peak is flat (|G| ≈ peak·(1 − c δ²)): a relative tol on the norm locates it to
    // ~√tol only.
    EXPECT_NEAR(h.omega, w_peak, 1e-4 * w_peak) << zeta;
    EXPECT_NEAR(gain_at(s, h.omega), h.norm, 1e-12 * peak) << zeta;
  }
  // ζ ≥ 1/√2: no resonance, the peak is the DC gain 1 at ω = 0.
  const double zeta = 0.9;
  const StateSpace s{(MatrixXd(2, 2) << 0, 1, -wn * wn, -2 * zeta * wn).finished(),
                     (MatrixXd(2, 1) << 0, wn * wn).finished(), (MatrixXd(1, 2) << 1, 0).finished(),
                     M1(0), 0};
  const HinfNorm h = hinf_norm(s);
  EXPECT_NEAR(h.norm, 1.0, 1e-12);
  EXPECT_EQ(h.omega, 0.0);
}

TEST(HinfNorm, PoleOnTheAxisIsInfinite) {
  // 1/(s² + 4): poles ±2j.
  const StateSpace osc{(MatrixXd(2, 2) << 0, 1, -4, 0).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                       (MatrixXd(1, 2) << 1, 0).finished(), M1(0.5), 0};
  HinfNorm h = hinf_norm(osc);
  EXPECT_EQ(h.norm, kInf);
  EXPECT_NEAR(h.omega, 2.0, 1e-12);
  // An integrator 1/s in parallel with a stable lag: pole at 0.
  const StateSpace integ{(MatrixXd(2, 2) << 0, 0, 0, -1).finished(), (MatrixXd(2, 1) << 1, 1).finished(),
                         (MatrixXd(1, 2) << 1, 1).finished(), M1(0), 0};
  h = hinf_norm(integ);
  EXPECT_EQ(h.norm, kInf);
  EXPECT_NEAR(h.omega, 0.0, 1e-12);
  // Discrete: a rotation by θ = 0.3 rad per sample (poles e^{±0.3j}), Ts = 0.01 s.
  const double th = 0.3, Ts = 0.01;
  const StateSpace rot{(MatrixXd(2, 2) << std::cos(th), -std::sin(th), std::sin(th), std::cos(th)).finished(),
                       (MatrixXd(2, 1) << 1, 0).finished(), (MatrixXd(1, 2) << 0, 1).finished(), M1(0), Ts};
  h = hinf_norm(rot);
  EXPECT_EQ(h.norm, kInf);
  EXPECT_NEAR(h.omega, th / Ts, 1e-9 * th / Ts);
}

TEST(HinfNorm, StaticGainIsSigmaMaxOfDAtInfiniteFrequency) {
  std::mt19937 rng(7);
  const MatrixXd D = test::randn(2, 3, rng);
  const double smax =
      std::sqrt(Eigen::SelfAdjointEigenSolver<MatrixXd>(D * D.transpose()).eigenvalues().maxCoeff());
  for (double Ts : {0.0, 0.1}) {
    HinfNorm h = hinf_norm(static_gain(D, Ts));
    EXPECT_NEAR(h.norm, smax, 1e-14 * smax);
    EXPECT_EQ(h.omega, kInf);
    // States that the input does not reach: still G ≡ D.
    const StateSpace noinput{-MatrixXd::Identity(3, 3) * (Ts > 0 ? 0.5 : 1.0), MatrixXd::Zero(3, 3),
                             test::randn(2, 3, rng), D, Ts};
    h = hinf_norm(noinput);
    EXPECT_NEAR(h.norm, smax, 1e-14 * smax);
    EXPECT_EQ(h.omega, kInf);
  }
  // A high-pass (s + 1)/(s + 2) = 1 − 1/(s + 2): |G| rises from 1/2 to 1 at ω → ∞.
  const HinfNorm h = hinf_norm(StateSpace{M1(-2), M1(1), M1(-1), M1(1), 0});
  EXPECT_NEAR(h.norm, 1.0, 1e-12);
  EXPECT_EQ(h.omega, kInf);
}

TEST(HinfNorm, UnstableSystemHasAFiniteLinfNorm) {
  // 1/(s − 1): |G(jω)| = 1/√(1 + ω²), sup 1 at ω = 0 (an L∞, not an H∞, norm).
  const HinfNorm h = hinf_norm(StateSpace{M1(1), M1(1), M1(1), M1(0), 0});
  EXPECT_NEAR(h.norm, 1.0, 1e-12);
  EXPECT_NEAR(h.omega, 0.0, 1e-12);
  // Discrete 1/(z − 2) (Ts = 1): |G(e^{jθ})| = 1/|e^{jθ} − 2|, sup 1 at θ = 0.
  const HinfNorm hd = hinf_norm(StateSpace{M1(2), M1(1), M1(1), M1(0), 1.0});
  EXPECT_NEAR(hd.norm, 1.0, 1e-12);
  EXPECT_NEAR(hd.omega, 0.0, 1e-12);
}

TEST(HinfNorm, AllPassIsFlat) {
  // 0.7 (s − 2)/(s + 2) = 0.7 − 2.8/(s + 2): |G(jω)| = 0.7 for every ω.
  const StateSpace c{M1(-2), M1(1), M1(-2.8), M1(0.7), 0};
  HinfNorm h = hinf_norm(c);
  EXPECT_NEAR(h.norm, 0.7, 1e-13);
  if (std::isfinite(h.omega)) {
    EXPECT_NEAR(gain_at(c, h.omega), 0.7, 1e-13);
  }
  // (1 − a z)/(z − a) = −a + (1 − a²)/(z − a), a = 0.6, Ts = 0.1: |G| = 1 on |z| = 1.
  const StateSpace d{M1(0.6), M1(1), M1(1 - 0.36), M1(-0.6), 0.1};
  h = hinf_norm(d);
  EXPECT_NEAR(h.norm, 1.0, 1e-13);
  ASSERT_TRUE(std::isfinite(h.omega));
  EXPECT_NEAR(gain_at(d, h.omega), 1.0, 1e-13);
}

TEST(HinfNorm, RandomContinuousMimoAgainstDenseSweep) {
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    for (bool with_d : {false, true}) {
      const StateSpace s = random_system(8, 2, 3, 0, with_d, seed);
      const HinfNorm h = hinf_norm(s);
      expect_matches_sweep(s, h, dense_sweep(s, -3, 3, 3000), 1e-9);
    }
  }
}

TEST(HinfNorm, RandomDiscreteMimoAgainstUnitCircleSweep) {
  for (unsigned seed : {11u, 12u, 13u}) {
    for (bool with_d : {false, true}) {
      const double Ts = 0.01;
      const StateSpace s = random_system(6, 3, 2, Ts, with_d, seed);
      const HinfNorm h = hinf_norm(s);
      ASSERT_GE(h.omega, 0.0);
      ASSERT_LE(h.omega, kPi / Ts * (1 + 1e-12));
      expect_matches_sweep(s, h, dense_sweep(s, 0, 0, 4000), 1e-9);
    }
  }
  // A lightly damped discrete resonance: z-poles 0.995·e^{±0.2j}.
  const double r = 0.995, th = 0.2, Ts = 0.002;
  const StateSpace s{(MatrixXd(2, 2) << r * std::cos(th), -r * std::sin(th), r * std::sin(th),
                      r * std::cos(th)).finished(),
                     (MatrixXd(2, 1) << 1, 0.3).finished(), (MatrixXd(1, 2) << 0.2, 1).finished(),
                     M1(0.1), Ts};
  const HinfNorm h = hinf_norm(s);
  EXPECT_NEAR(h.omega * Ts, th, 0.01);
  expect_matches_sweep(s, h, dense_sweep(s, 0, 0, 20000), 1e-9);
}

TEST(HinfNorm, StiffLightlyDampedStructureAgainstDenseSweep) {
  // 8 modes 0.5 … 500 rad/s, ζ = 0.005: peaks ~100× the static response, entries of A
  // to 2.5e5.
  const test::StiffStructure st = test::stiff_structure(8, 0.5, 500, 0.005, 21);
  const StateSpace s{st.A, st.B, st.H, MatrixXd::Zero(2, 1), 0};
  const HinfNorm h = hinf_norm(s);
  // Near a slow resonance G itself is defined to ~ε·ω_max²/(2ζω_k²) relative
  // (control/frequency_response.h); both evaluations agree to far better than 1e-6.
  expect_matches_sweep(s, h, dense_sweep(s, -2, 4, 8000), 1e-7);
}

TEST(HinfNorm, BadArguments) {
  const StateSpace s{M1(-1), M1(1), M1(1), M1(0), 0};
  for (double tol : {0.0, 1.0, -1e-3, 2.0, std::nan("")})
    expect_invalid([&] { hinf_norm(s, tol); }, "hinf_norm: tol");
  StateSpace bad = s;
  bad.A(0, 0) = std::nan("");
  expect_invalid([&] { hinf_norm(bad); }, "hinf_norm: sys.A");
  bad = s;
  bad.B = MatrixXd::Ones(2, 1);
  expect_invalid([&] { hinf_norm(bad); }, "sys.B");
  bad = s;
  bad.Ts = -1;
  expect_invalid([&] { hinf_norm(bad); }, "sys.Ts");
}

}  // namespace test_hinf_norm
}  // namespace flexlab
