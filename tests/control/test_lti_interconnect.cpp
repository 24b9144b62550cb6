// series / parallel / feedback / append against transfer-function algebra done by
// hand: k/(s+a) under gain K is k/(s+a+kK) (pole, DC gain, both signs, discrete
// too); P/(1+PC) for a dynamic controller with feedthrough in both, at several
// frequencies; G2·G1, G1+G2 and the block diagonal; ill-posed algebraic loops, Ts
// and dimension mismatches. lower_lft against P11 + P12 K (I − P22 K)⁻¹ P21 evaluated
// from the blocks' own transfer matrices (random P with D22 ≠ 0, dynamic and static K),
// and feedback() as the LFT of the standard arrangement [G G; G G].
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>

#include "control/interconnect.h"

#include "lti_fixtures.h"

namespace flexlab {
namespace test_lti_interconnect {

using test::M1;
using test::expect_invalid;
using test::tf_at;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

// k/(s + a) + d
StateSpace lag(double k, double a, double d = 0, double Ts = 0) {
  return StateSpace{M1(-a), M1(k), M1(1), M1(d), Ts};
}

const cd kPoints[] = {cd(0, 0.3), cd(0, 2), cd(0, 40), cd(1.5, -0.7)};

TEST(LtiInterconnect, FeedbackOfFirstOrderWithStaticGain) {
  const double k = 3, a = 2, K = 1.5;
  const StateSpace cl = feedback(lag(k, a), static_gain(M1(K)));
  ASSERT_EQ(num_states(cl), 1);
  EXPECT_NEAR(poles(cl)(0).real(), -(a + k * K), 1e-14);
  EXPECT_NEAR(dc_gain(cl)(0, 0), k / (a + k * K), 1e-14);
  for (cd s : kPoints) EXPECT_LT(std::abs(tf_at(cl, s)(0, 0) - k / (s + a + k * K)), 1e-14);
  // positive feedback: k/(s + a − kK), unstable for kK > a
  const StateSpace pos = feedback(lag(k, a), static_gain(M1(K)), +1);
  EXPECT_NEAR(poles(pos)(0).real(), -(a - k * K), 1e-14);
  EXPECT_FALSE(is_stable(pos));
  // discrete x⁺ = αx + βu under u = r − K y: pole α − βK, gain β/(1 − α + βK)
  const double al = 0.9, be = 0.2, Ts = 0.01;
  const StateSpace d = feedback(StateSpace{M1(al), M1(be), M1(1), M1(0), Ts}, static_gain(M1(K), Ts));
  EXPECT_EQ(d.Ts, Ts);
  EXPECT_NEAR(d.A(0, 0), al - be * K, 1e-15);
  EXPECT_NEAR(dc_gain(d)(0, 0), be / (1 - al + be * K), 1e-14);
}

TEST(LtiInterconnect, FeedbackWithDynamicControllerAndFeedthrough) {
  // P(s) = 1/(s² + 0.4 s + 4) + 0.2,  C(s) = (2s + 1)/(s + 3) = 2 − 5/(s + 3).
  const StateSpace P{(MatrixXd(2, 2) << 0, 1, -4, -0.4).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                     (MatrixXd(1, 2) << 1, 0).finished(), M1(0.2), 0};
  const StateSpace C{M1(-3), M1(1), M1(-5), M1(2), 0};
  auto Pf = [](cd s) { return 1.0 / (s * s + 0.4 * s + 4.0) + 0.2; };
  auto Cf = [](cd s) { return (2.0 * s + 1.0) / (s + 3.0); };
  const StateSpace neg = feedback(P, C), pos = feedback(P, C, +1);
  EXPECT_EQ(num_states(neg), 3);
  for (cd s : kPoints) {
    const cd en = Pf(s) / (1.0 + Pf(s) * Cf(s)), ep = Pf(s) / (1.0 - Pf(s) * Cf(s));
    EXPECT_LT(std::abs(tf_at(neg, s)(0, 0) - en), 1e-13 * std::abs(en)) << s;
    EXPECT_LT(std::abs(tf_at(pos, s)(0, 0) - ep), 1e-13 * std::abs(ep)) << s;
  }
}

TEST(LtiInterconnect, FeedbackMimoLoopAgainstMatrixFormula) {
  // 2-input 2-output plant with D ≠ 0 and a static 2x2 controller: closed loop
  // (I + P K)⁻¹ P evaluated by complex matrices at each frequency.
  const StateSpace P{(MatrixXd(3, 3) << -1, 0.5, 0, 0, -2, 1, 0.3, 0, -4).finished(),
                     (MatrixXd(3, 2) << 1, 0, 0, 1, 1, 1).finished(),
                     (MatrixXd(2, 3) << 1, 0, 1, 0, 1, 0).finished(),
                     (MatrixXd(2, 2) << 0.1, 0, 0.2, 0.3).finished(), 0};
  const MatrixXd K = (MatrixXd(2, 2) << 2, 0.5, -0.3, 1).finished();
  const StateSpace cl = feedback(P, static_gain(K));
  for (cd s : kPoints) {
    const MatrixXcd Ps = tf_at(P, s);
    const MatrixXcd ref = (MatrixXcd::Identity(2, 2) + Ps * K.cast<cd>()).inverse() * Ps;
    EXPECT_LT((tf_at(cl, s) - ref).norm(), 1e-13 * ref.norm()) << s;
  }
}

TEST(LtiInterconnect, IllPosedAlgebraicLoopThrows) {
  // D1 D2 = 1 with positive feedback: (1 − D1 D2) y = … has no solution.
  expect_invalid([] { (void)feedback(lag(1, 1, 0.5), static_gain(M1(2)), +1); },
                 "feedback: I - sign*plant.D*controller.D is singular");
  expect_invalid([] { (void)feedback(static_gain(M1(1)), static_gain(M1(-1))); }, "ill-posed");
  // negative feedback of the same is fine: 0.5/(1 + 1) static part
  EXPECT_NO_THROW((void)feedback(lag(1, 1, 0.5), static_gain(M1(2))));
}

TEST(LtiInterconnect, SeriesIsTheProductOfTransferFunctions) {
  // G1 = 2/(s + 1), G2 = 3/(s + 5) + 0.1: y = G2 G1 u.
  const StateSpace s = series(lag(2, 1), lag(3, 5, 0.1));
  EXPECT_EQ(num_states(s), 2);
  for (cd z : kPoints) {
    const cd e = (3.0 / (z + 5.0) + 0.1) * (2.0 / (z + 1.0));
    EXPECT_LT(std::abs(tf_at(s, z)(0, 0) - e), 1e-14 * std::abs(e)) << z;
  }
  // MIMO order matters: G2(2x3)·G1(3x1)
  const StateSpace g1{M1(-1), M1(1), (MatrixXd(3, 1) << 1, 2, 3).finished(),
                      (MatrixXd(3, 1) << 0, 0.5, 0).finished(), 0};
  const StateSpace g2 = static_gain((MatrixXd(2, 3) << 1, 0, -1, 0, 2, 0).finished());
  const StateSpace s2 = series(g1, g2);
  EXPECT_EQ(num_inputs(s2), 1);
  EXPECT_EQ(num_outputs(s2), 2);
  for (cd z : kPoints) {
    const MatrixXcd ref = tf_at(g2, z) * tf_at(g1, z);
    EXPECT_LT((tf_at(s2, z) - ref).norm(), 1e-14 * ref.norm());
  }
  expect_invalid([&] { (void)series(g2, g1); }, "series: sys2 has 1 inputs, sys1 has 2 outputs");
}

TEST(LtiInterconnect, ParallelIsTheSum) {
  const StateSpace p = parallel(lag(2, 1, 0.3), lag(-1, 4));
  for (cd z : kPoints) {
    const cd e = 2.0 / (z + 1.0) + 0.3 - 1.0 / (z + 4.0);
    EXPECT_LT(std::abs(tf_at(p, z)(0, 0) - e), 1e-14 * std::abs(e)) << z;
  }
  EXPECT_NEAR(dc_gain(p)(0, 0), 2 + 0.3 - 0.25, 1e-14);
  const StateSpace two_out{M1(-1), M1(1), MatrixXd::Ones(2, 1), MatrixXd::Zero(2, 1), 0};
  expect_invalid([&] { (void)parallel(lag(1, 1), two_out); }, "parallel: sys2 has 2 outputs");
  expect_invalid([&] { (void)parallel(lag(1, 1), static_gain(MatrixXd::Ones(1, 2))); },
                 "parallel: sys2 has 2 inputs");
}

TEST(LtiInterconnect, AppendIsBlockDiagonal) {
  const StateSpace a = append(lag(2, 1, 0.3), static_gain((MatrixXd(2, 1) << 4, 5).finished()));
  ASSERT_EQ(num_inputs(a), 2);
  ASSERT_EQ(num_outputs(a), 3);
  ASSERT_EQ(num_states(a), 1);
  for (cd z : kPoints) {
    const MatrixXcd G = tf_at(a, z);
    EXPECT_LT(std::abs(G(0, 0) - (2.0 / (z + 1.0) + 0.3)), 1e-14);
    EXPECT_EQ(G(0, 1), cd(0));
    EXPECT_EQ(G(1, 0), cd(0));
    EXPECT_EQ(G(2, 0), cd(0));
    EXPECT_EQ(G(1, 1), cd(4));
    EXPECT_EQ(G(2, 1), cd(5));
  }
}

TEST(LtiInterconnect, MismatchesThrowNamingTheArgument) {
  const StateSpace c = lag(1, 1), d = lag(1, 1, 0, 0.01), d2 = lag(1, 1, 0, 0.02);
  expect_invalid([&] { (void)series(c, d); }, "series: sys1.Ts = 0 s and sys2.Ts = 0.01 s differ");
  expect_invalid([&] { (void)parallel(d, d2); }, "parallel: sys1.Ts = 0.01 s and sys2.Ts = 0.02 s");
  expect_invalid([&] { (void)feedback(d, static_gain(M1(1))); }, "controller.Ts = 0 s");
  expect_invalid([&] { (void)append(c, d); }, "append: sys1.Ts");
  expect_invalid([&] { (void)feedback(c, static_gain(M1(1)), 0); }, "feedback: sign must be -1");
  const StateSpace two_in = static_gain(MatrixXd::Ones(1, 2));
  expect_invalid([&] { (void)feedback(two_in, static_gain(M1(1))); },
                 "feedback: controller has 1 outputs, plant has 2 inputs");
  expect_invalid([&] { (void)feedback(c, two_in); },
                 "feedback: controller has 2 inputs, plant has 1 outputs");
  StateSpace bad = c;
  bad.A(0, 0) = NAN;
  expect_invalid([&] { (void)series(c, bad); }, "series: sys2.A has a non-finite entry");
  expect_invalid([&] { (void)feedback(bad, c); }, "feedback: plant.A");
}

// F_l(P, K) at s from the blocks of P(s) and K(s): P11 + P12 K (I − P22 K)⁻¹ P21.
MatrixXcd lft_formula(const StateSpace& P, const StateSpace& K, int nm, int nc, cd s) {
  const MatrixXcd Ps = tf_at(P, s), Ks = tf_at(K, s);
  const Eigen::Index p1 = Ps.rows() - nm, m1 = Ps.cols() - nc;
  const MatrixXcd P11 = Ps.topLeftCorner(p1, m1), P12 = Ps.topRightCorner(p1, nc);
  const MatrixXcd P21 = Ps.bottomLeftCorner(nm, m1), P22 = Ps.bottomRightCorner(nm, nc);
  const MatrixXcd I = MatrixXcd::Identity(nm, nm);
  return P11 + P12 * Ks * (I - P22 * Ks).partialPivLu().solve(P21);
}

const cd kLftPoints[] = {cd(0, 0.1), cd(0, 1.7), cd(0, 25), cd(0.8, 3), cd(-0.3, -6)};

TEST(LtiInterconnect, LowerLftMatchesTheTransferFunctionFormula) {
  std::mt19937 rng(4711);
  // P: 5 states, inputs [w (3); u (2)], outputs [z (2); y (3)], every D block nonzero.
  const int nm = 3, nc = 2;
  const StateSpace P{test::randn(5, 5, rng) - 3 * MatrixXd::Identity(5, 5), test::randn(5, 5, rng),
                     test::randn(5, 5, rng), 0.4 * test::randn(5, 5, rng), 0};
  ASSERT_GT(P.D.bottomRightCorner(nm, nc).norm(), 0.1);
  const StateSpace K{test::randn(4, 4, rng) - 2 * MatrixXd::Identity(4, 4), test::randn(4, nm, rng),
                     test::randn(nc, 4, rng), 0.5 * test::randn(nc, nm, rng), 0};
  const StateSpace cl = lower_lft(P, K, nm, nc);
  ASSERT_EQ(num_states(cl), 9);
  ASSERT_EQ(num_inputs(cl), 3);
  ASSERT_EQ(num_outputs(cl), 2);
  for (cd s : kLftPoints) {
    const MatrixXcd ref = lft_formula(P, K, nm, nc, s);
    EXPECT_LT((tf_at(cl, s) - ref).norm(), 1e-12 * ref.norm()) << s;
  }
  // a static K: the state stays P's
  const StateSpace Ks = static_gain(0.3 * test::randn(nc, nm, rng));
  const StateSpace cls = lower_lft(P, Ks, nm, nc);
  ASSERT_EQ(num_states(cls), 5);
  for (cd s : kLftPoints) {
    const MatrixXcd ref = lft_formula(P, Ks, nm, nc, s);
    EXPECT_LT((tf_at(cls, s) - ref).norm(), 1e-12 * ref.norm()) << s;
  }
  // SISO loop of a scalar plant: z = x, y = x + 0.5 u, K = k: F_l = 1/(s + 1 − k/(1 − 0.5k)).
  const StateSpace p1{M1(-1), (MatrixXd(1, 2) << 1, 1).finished(), (MatrixXd(2, 1) << 1, 1).finished(),
                      (MatrixXd(2, 2) << 0, 0, 0, 0.5).finished(), 0};
  const double k = 0.8;
  const StateSpace c1 = lower_lft(p1, static_gain(M1(k)), 1, 1);
  ASSERT_EQ(num_states(c1), 1);
  EXPECT_NEAR(c1.A(0, 0), -1 + k / (1 - 0.5 * k), 1e-15);
  for (cd s : kLftPoints) {
    const cd e = 1.0 / (s + 1.0 - k / (1 - 0.5 * k));
    EXPECT_LT(std::abs(tf_at(c1, s)(0, 0) - e), 1e-14 * std::abs(e)) << s;
  }
}

TEST(LtiInterconnect, FeedbackIsTheLowerLftOfTheStandardArrangement) {
  // u = r + σ K(y), y = G(u) is F_l(P, σK) with P = [G G; G G]: w = r, z = y, the
  // measurement y, the control K's output.
  const StateSpace G{(MatrixXd(3, 3) << -1, 0.5, 0, 0, -2, 1, 0.3, 0, -4).finished(),
                     (MatrixXd(3, 2) << 1, 0, 0, 1, 1, 1).finished(),
                     (MatrixXd(2, 3) << 1, 0, 1, 0, 1, 0).finished(),
                     (MatrixXd(2, 2) << 0.1, 0, 0.2, 0.3).finished(), 0};
  const StateSpace K{(MatrixXd(2, 2) << -3, 1, 0, -5).finished(), (MatrixXd(2, 2) << 1, 0, 2, 1).finished(),
                     (MatrixXd(2, 2) << 1, -1, 0.5, 2).finished(),
                     (MatrixXd(2, 2) << 0.7, 0.1, -0.2, 0.4).finished(), 0};
  StateSpace P;
  P.A = G.A;
  P.B = (MatrixXd(3, 4) << G.B, G.B).finished();
  P.C = (MatrixXd(4, 3) << G.C, G.C).finished();
  P.D = (MatrixXd(4, 4) << G.D, G.D, G.D, G.D).finished();
  for (int sign : {-1, +1}) {
    StateSpace sK = K;
    sK.C *= sign;
    sK.D *= sign;
    const StateSpace fb = feedback(G, K, sign), lft = lower_lft(P, sK, 2, 2);
    ASSERT_EQ(num_states(lft), num_states(fb));
    // same state [x_G; x_K]: the same realization, not only the same transfer function
    EXPECT_LT((fb.A - lft.A).norm(), 1e-13 * fb.A.norm()) << sign;
    EXPECT_LT((fb.B - lft.B).norm(), 1e-13 * fb.B.norm()) << sign;
    EXPECT_LT((fb.C - lft.C).norm(), 1e-13 * fb.C.norm()) << sign;
    EXPECT_LT((fb.D - lft.D).norm(), 1e-13 * fb.D.norm()) << sign;
    for (cd s : kLftPoints) {
      const MatrixXcd ref = tf_at(fb, s);
      EXPECT_LT((tf_at(lft, s) - ref).norm(), 1e-12 * ref.norm()) << s;
    }
  }
}

TEST(LtiInterconnect, LowerLftIllPosedAndMismatchesThrow) {
  // D22·D_K = 1: (1 − D22 D_K) y = … has no solution.
  const StateSpace P{M1(-1), (MatrixXd(1, 2) << 1, 1).finished(), (MatrixXd(2, 1) << 1, 1).finished(),
                     (MatrixXd(2, 2) << 0, 0, 0, 0.5).finished(), 0};
  expect_invalid([&] { (void)lower_lft(P, static_gain(M1(2)), 1, 1); }, "lower_lft: I - D22*K.D is singular");
  expect_invalid([&] { (void)lower_lft(P, lag(1, 1, 2), 1, 1); }, "ill-posed");
  EXPECT_NO_THROW((void)lower_lft(P, static_gain(M1(-2)), 1, 1));
  expect_invalid([&] { (void)lower_lft(P, static_gain(M1(1)), 0, 1); }, "lower_lft: measurements must be >= 1");
  expect_invalid([&] { (void)lower_lft(P, static_gain(M1(1)), 2, 1); }, "measurements must be >= 1 and < P's 2 outputs");
  expect_invalid([&] { (void)lower_lft(P, static_gain(M1(1)), 1, 2); }, "lower_lft: controls must be >= 1 and < P's 2 inputs");
  expect_invalid([&] { (void)lower_lft(P, static_gain(MatrixXd::Ones(1, 2)), 1, 1); },
                 "lower_lft: K has 2 inputs, expected measurements = 1");
  expect_invalid([&] { (void)lower_lft(P, static_gain(MatrixXd::Ones(2, 1)), 1, 1); },
                 "lower_lft: K has 2 outputs, expected controls = 1");
  expect_invalid([&] { (void)lower_lft(P, static_gain(M1(1), 0.01), 1, 1); }, "lower_lft: P.Ts = 0 s and K.Ts = 0.01 s");
  StateSpace bad = P;
  bad.B(0, 1) = NAN;
  expect_invalid([&] { (void)lower_lft(bad, static_gain(M1(1)), 1, 1); }, "lower_lft: P.B has a non-finite entry");
}

}  // namespace test_lti_interconnect
}  // namespace flexlab
