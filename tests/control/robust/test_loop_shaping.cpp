// loop_shaping (SB10ID, γ by hinf_norm) against oracles that do not use it:
//  - SLICOT's published SB10ID example (TSB10ID.f, SB10ID.dat/.res, read row by row):
//    our K_s is −(the published Ak, Bk, Ck, Dk) (SB10ID's controller is for positive
//    feedback), entries to their 4 decimals and the transfer matrix at several s;
//  - the closed loop of G with K = W1 K_s W2 (negative feedback, feedback()) is stable,
//    and G_s, K are W2 G W1 and W1 K_s W2 as transfer matrices;
//  - γ = the H∞ norm of the four-block [I; K_s](I + G_s K_s)⁻¹[I  G_s] from a dense
//    frequency sweep built from the transfer matrices of G, W1, W2 and K_s alone;
//  - first-order plants, whose optimal margin is derived by hand (below);
//  - bad input (invalid_argument naming the field), unsolvable plants (runtime_error).
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "control/interconnect.h"
#include "control/robust/loop_shaping.h"

#include "../lti_fixtures.h"

namespace flexlab {
namespace test_loop_shaping {

using test::expect_invalid;
using test::M1;
using test::tf_at;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using cd = std::complex<double>;

template <class F>
void expect_runtime(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected std::runtime_error mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    ADD_FAILURE() << "invalid_argument, expected runtime_error: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

/// σ̄ of [I; K_s](I + G_s K_s)⁻¹[I  G_s] at s = jω, G_s = W2 G W1, each evaluated by
/// tf_at (a dense complex LU of its own realization).
double four_block_sigma(const StateSpace& G, const StateSpace& W1, const StateSpace& W2,
                        const StateSpace& Ks, double w) {
  const cd s(0, w);
  const MatrixXcd Gs = tf_at(W2, s) * tf_at(G, s) * tf_at(W1, s);
  const MatrixXcd K = tf_at(Ks, s);
  const Eigen::Index p = Gs.rows(), m = Gs.cols();
  const MatrixXcd S = (MatrixXcd::Identity(p, p) + Gs * K).inverse();
  MatrixXcd left(p + m, p), right(p, p + m);
  left << MatrixXcd::Identity(p, p), K;
  right << MatrixXcd::Identity(p, p), Gs;
  return Eigen::JacobiSVD<MatrixXcd>(left * S * right).singularValues()(0);
}

/// max over ω = 0, a 4000-point log grid on [1e-4, 1e5] rad/s refined three times
/// around the best point, and a very large ω (the limit ω → ∞).
double four_block_sweep(const StateSpace& G, const StateSpace& W1, const StateSpace& W2,
                        const StateSpace& Ks, double* peak_omega = nullptr) {
  auto f = [&](double w) { return four_block_sigma(G, W1, W2, Ks, w); };
  double best = f(0), wbest = 0;
  const int N = 4000;
  for (int i = 0; i <= N; ++i) {
    const double w = std::pow(10.0, -4 + 9.0 * i / N);
    const double v = f(w);
    if (v > best) best = v, wbest = w;
  }
  if (wbest > 0) {
    double r = std::pow(10.0, 9.0 / N);
    for (int pass = 0; pass < 3; ++pass) {
      const double lo = wbest / r, hi = wbest * r;
      for (int i = 0; i <= 200; ++i) {
        const double w = lo * std::pow(hi / lo, i / 200.0);
        const double v = f(w);
        if (v > best) best = v, wbest = w;
      }
      r = std::pow(hi / lo, 1.0 / 200.0);
    }
  }
  const double vinf = f(1e9);
  if (vinf > best) best = vinf, wbest = 1e9;
  if (peak_omega) *peak_omega = wbest;
  return best;
}

StateSpace eye(Eigen::Index k) { return static_gain(MatrixXd::Identity(k, k)); }

// SB10ID.dat: n = 6, m = 2, np = 3, FACTOR = 1 (matrices row-wise).
StateSpace sb10id_plant() {
  MatrixXd A(6, 6), B(6, 2), C(3, 6), D(3, 2);
  A << -1, 0, 4, 5, -3, -2, -2, 4, -7, -2, 0, 3, -6, 9, -5, 0, 2, -1, -8, 4, 7, -1, -3, 0, 2, 5, 8, -9,
      1, -4, 3, -5, 8, 0, 2, -6;
  B << -3, -4, 2, 0, -5, -7, 4, -6, -3, 9, 1, -2;
  C << 1, -1, 2, -4, 0, -3, -3, 0, 5, -1, 1, 1, -7, 5, 0, -8, 2, -2;
  D << 1, -2, 0, 4, 5, -3;
  return StateSpace{A, B, C, D, 0};
}

// SB10ID.res: the positive-feedback controller, NK = 5.
StateSpace sb10id_published_controller() {
  MatrixXd AK(5, 5), BK(5, 3), CK(2, 5), DK(2, 3);
  AK << -39.0671, 9.9293, 22.2322, -27.4113, 43.8655, -6.6117, 3.0006, 11.0878, -11.4130, 15.4269,
      33.6805, -6.6934, -23.9953, 14.1438, -33.4358, -32.3191, 9.7316, 25.4033, -24.0473, 42.0517,
      -44.1655, 18.7767, 34.8873, -42.4369, 50.8437;
  BK << -10.2905, -16.5382, -10.9782, -4.3598, -8.7525, -5.1447, 6.5962, 1.8975, 6.2316, -9.8770,
      -14.7041, -11.8778, -9.6726, -22.7309, -18.2692;
  CK << -0.6647, -0.0599, -1.0376, 0.5619, 1.7297, -8.4202, 3.9573, 7.3094, -7.6283, 10.6768;
  DK << 0.8466, 0.4979, -0.6993, -1.2226, -4.8689, -4.5056;
  return StateSpace{AK, BK, CK, DK, 0};
}

const cd kPoints[] = {cd(0, 0), cd(0, 0.3), cd(0, 2), cd(0, 15), cd(0, 300), cd(1, -5)};

TEST(LoopShaping, PublishedSB10IDControllerWithTheSignFlipped) {
  const StateSpace G = sb10id_plant();
  const LoopShaping r = loop_shaping(G, eye(2), eye(3), 1.0);
  const StateSpace Kp = sb10id_published_controller();
  ASSERT_EQ(num_states(r.shaped_controller), 5);
  ASSERT_EQ(num_inputs(r.shaped_controller), 3);
  ASSERT_EQ(num_outputs(r.shaped_controller), 2);
  // K_s = −K_SB10ID: the same Ak, Bk; Ck, Dk negated (4 printed decimals)
  EXPECT_LT((r.shaped_controller.A - Kp.A).cwiseAbs().maxCoeff(), 6e-5);
  EXPECT_LT((r.shaped_controller.B - Kp.B).cwiseAbs().maxCoeff(), 6e-5);
  EXPECT_LT((r.shaped_controller.C + Kp.C).cwiseAbs().maxCoeff(), 6e-5);
  EXPECT_LT((r.shaped_controller.D + Kp.D).cwiseAbs().maxCoeff(), 6e-5);
  for (cd s : kPoints) {
    const MatrixXcd ref = -tf_at(Kp, s);
    EXPECT_LT((tf_at(r.shaped_controller, s) - ref).norm(), 1e-3 * ref.norm()) << s;
    // identity weights: G_s = G, K = K_s
    EXPECT_LT((tf_at(r.shaped_plant, s) - tf_at(G, s)).norm(), 1e-13 * tf_at(G, s).norm()) << s;
    EXPECT_LT((tf_at(r.controller, s) - tf_at(r.shaped_controller, s)).norm(), 1e-13 * ref.norm()) << s;
  }
  // the published controller in positive feedback, ours in negative: both stable
  EXPECT_TRUE(is_stable(feedback(G, Kp, +1)));
  EXPECT_TRUE(is_stable(feedback(G, r.controller)));
}

TEST(LoopShaping, GammaIsTheFourBlockNormFromADenseSweep) {
  const StateSpace G = sb10id_plant();
  const LoopShaping opt = loop_shaping(G, eye(2), eye(3), 1.0);
  const LoopShaping sub = loop_shaping(G, eye(2), eye(3), 1.1);
  for (const LoopShaping* r : {&opt, &sub}) {
    double w = 0;
    const double sweep = four_block_sweep(G, eye(2), eye(3), r->shaped_controller, &w);
    std::printf("SB10ID example: gamma = %.10g, sweep = %.10g at %.3g rad/s, ratio = %.12f\n", r->gamma,
                sweep, w, sweep / r->gamma);
    EXPECT_LE(sweep, r->gamma * (1 + 1e-9));
    EXPECT_GE(sweep, r->gamma * (1 - 1e-6));
    EXPECT_DOUBLE_EQ(r->margin, 1 / r->gamma);
  }
  // the suboptimal controller stays within factor·γ_min, and above γ_min
  EXPECT_GE(sub.gamma, opt.gamma * (1 - 1e-9));
  EXPECT_LE(sub.gamma, 1.1 * opt.gamma);
  EXPECT_TRUE(is_stable(feedback(G, sub.controller)));
}

// G(s) = 10/(s + 1) + 25/(s² + 0.5 s + 25) shaped by an integral-like W1 = (s + 2)/(s + 0.01)
// and W2 = 2: the controller runs on G as K = W1 K_s W2.
TEST(LoopShaping, WeightedFlexiblePlant) {
  const StateSpace G{(MatrixXd(3, 3) << -1, 0, 0, 0, 0, 1, 0, -25, -0.5).finished(),
                     (MatrixXd(3, 1) << 1, 0, 1).finished(), (MatrixXd(1, 3) << 10, 25, 0).finished(),
                     M1(0), 0};
  const StateSpace W1{M1(-0.01), M1(1), M1(1.99), M1(1), 0};  // 1 + 1.99/(s + 0.01)
  const StateSpace W2 = static_gain(M1(2));
  for (double factor : {1.0, 1.1}) {
    const LoopShaping r = loop_shaping(G, W1, W2, factor);
    EXPECT_EQ(num_states(r.shaped_plant), 4);
    for (cd s : kPoints) {
      const MatrixXcd gs = tf_at(W2, s) * tf_at(G, s) * tf_at(W1, s);
      EXPECT_LT((tf_at(r.shaped_plant, s) - gs).norm(), 1e-12 * gs.norm()) << s;
      const MatrixXcd k = tf_at(W1, s) * tf_at(r.shaped_controller, s) * tf_at(W2, s);
      EXPECT_LT((tf_at(r.controller, s) - k).norm(), 1e-12 * k.norm()) << s;
    }
    EXPECT_TRUE(is_stable(feedback(G, r.controller))) << factor;
    EXPECT_TRUE(is_stable(feedback(r.shaped_plant, r.shaped_controller))) << factor;
    double w = 0;
    const double sweep = four_block_sweep(G, W1, W2, r.shaped_controller, &w);
    std::printf("weighted flexible plant, factor %.2f: gamma = %.10g, sweep = %.10g at %.3g rad/s, "
                "ratio = %.12f, margin = %.4f\n",
                factor, r.gamma, sweep, w, sweep / r.gamma, r.margin);
    EXPECT_LE(sweep, r.gamma * (1 + 1e-9));
    EXPECT_GE(sweep, r.gamma * (1 - 1e-6));
    EXPECT_GT(r.margin, 0.25);  // a usual target, met by this shaping
  }
}

// G = k/(s + a), r = √(a² + k²). Normalized coprime factors G = N M⁻¹: N = k/(s + r),
// M = (s + a)/(s + r) (|N|² + |M|² = (k² + ω² + a²)/(ω² + r²) = 1). [N M] = [0 1] +
// [k, a − r]/(s + r) has one Hankel singular value, σ² = P·Q with the Gramians
// P = (k² + (r − a)²)/(2r) = 2r(r − a)/(2r), Q = 1/(2r): σ² = (r − a)/(2r). The optimal
// normalized coprime margin b_opt = √(1 − σ²) = √((1 + a/r)/2), γ_opt = 1/b_opt
// (a = 0, the integrator k/s: b_opt = 1/√2, the textbook value).
double gamma_opt_first_order(double a, double k) {
  const double r = std::hypot(a, k);
  return 1 / std::sqrt((1 + a / r) / 2);
}

StateSpace first_order(double a, double k) { return StateSpace{M1(-a), M1(1), M1(k), M1(0), 0}; }

TEST(LoopShaping, FirstOrderPlantsReachTheHandDerivedMargin) {
  // Two channels, G = diag(2/(s + 1), 1/(s + 3)): the factors and the four-block are
  // diagonal, γ_opt = max of the channels' (here the first, 1.1756). factor = 1: the
  // optimal controller (order 1: SB10ID drops the singular direction).
  const double g1 = gamma_opt_first_order(1, 2), g2 = gamma_opt_first_order(3, 1);
  ASSERT_GT(g1, g2);
  const StateSpace diag = append(first_order(1, 2), first_order(3, 1));
  const LoopShaping d = loop_shaping(diag, eye(2), eye(2), 1.0);
  EXPECT_EQ(num_states(d.shaped_controller), 1);
  EXPECT_NEAR(d.gamma, g1, 1e-9 * g1);
  EXPECT_NEAR(d.margin, 1 / g1, 1e-9);
  EXPECT_NEAR(four_block_sweep(diag, eye(2), eye(2), d.shaped_controller), g1, 1e-6 * g1);
  EXPECT_TRUE(is_stable(feedback(diag, d.controller)));
  // One channel: γ_opt ≤ γ ≤ factor·γ_opt for factors just above 1 and 1.1.
  for (double a : {1.0, 3.0, 0.0}) {
    const double g = gamma_opt_first_order(a, 2);
    for (double factor : {1 + 1e-6, 1.1}) {
      const LoopShaping r = loop_shaping(first_order(a, 2), eye(1), eye(1), factor);
      EXPECT_GE(r.gamma, g * (1 - 1e-9)) << a << " " << factor;
      EXPECT_LE(r.gamma, factor * g * (1 + 1e-9)) << a << " " << factor;
      EXPECT_TRUE(is_stable(feedback(first_order(a, 2), r.controller))) << a;
    }
  }
  EXPECT_NEAR(loop_shaping(first_order(0, 5), eye(1), eye(1), 1 + 1e-6).margin, 1 / std::sqrt(2.0), 2e-6);
  // factor = 1 for one state: the optimal controller is static; SB10ID's descriptor
  // reduction keeps a state at ~−1/ε with zero gains (K_s ≈ 0), which the γ guard reports.
  expect_runtime([] { (void)loop_shaping(first_order(1, 2), eye(1), eye(1), 1.0); },
                 "order reduction failed numerically; use factor > 1");
}

TEST(LoopShaping, UnsolvablePlantsThrowRuntimeErrorNamingSB10ID) {
  // x1 (λ = 1) is not reached by u: no stabilizing X.
  const StateSpace unstab{(MatrixXd(2, 2) << 1, 0, 0, -1).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                          (MatrixXd(1, 2) << 1, 1).finished(), M1(0), 0};
  expect_runtime([&] { (void)loop_shaping(unstab, eye(1), eye(1)); }, "loop_shaping: SLICOT SB10ID INFO=1");
  // x1 not seen by y: no stabilizing Z.
  const StateSpace undet{(MatrixXd(2, 2) << 1, 0, 0, -1).finished(), (MatrixXd(2, 1) << 1, 1).finished(),
                         (MatrixXd(1, 2) << 0, 1).finished(), M1(0), 0};
  expect_runtime([&] { (void)loop_shaping(undet, eye(1), eye(1)); }, "SB10ID INFO=2: the Z-Riccati");
}

TEST(LoopShaping, BadInputNamesTheField) {
  const StateSpace G = sb10id_plant();
  expect_invalid([&] { (void)loop_shaping(G, eye(2), eye(3), 0.99); }, "loop_shaping: factor must be finite and >= 1");
  expect_invalid([&] { (void)loop_shaping(G, eye(2), eye(3), NAN); }, "factor");
  expect_invalid([&] { (void)loop_shaping(G, eye(3), eye(3)); }, "loop_shaping: W1 is 3x3 (outputs x inputs), expected 2x2");
  expect_invalid([&] { (void)loop_shaping(G, static_gain(MatrixXd::Ones(2, 1)), eye(3)); }, "W1 is 2x1");
  expect_invalid([&] { (void)loop_shaping(G, eye(2), eye(2)); }, "loop_shaping: W2 is 2x2 (outputs x inputs), expected 3x3");
  StateSpace disc = G;
  disc.Ts = 0.01;
  expect_invalid([&] { (void)loop_shaping(disc, eye(2), eye(3)); }, "loop_shaping: G.Ts = 0.01 s");
  expect_invalid([&] { (void)loop_shaping(G, static_gain(MatrixXd::Identity(2, 2), 0.01), eye(3)); },
                 "loop_shaping: W1.Ts = 0.01 s");
  expect_invalid([&] { (void)loop_shaping(G, eye(2), static_gain(MatrixXd::Identity(3, 3), 0.01)); },
                 "loop_shaping: W2.Ts");
  StateSpace nan = G;
  nan.A(2, 3) = NAN;
  expect_invalid([&] { (void)loop_shaping(nan, eye(2), eye(3)); }, "loop_shaping: G.A has a non-finite entry");
  StateSpace badw = first_order(1, 1);
  badw.B = MatrixXd::Ones(2, 1);
  expect_invalid([&] { (void)loop_shaping(G, badw, eye(3)); },
                 "loop_shaping: W1.B is 2x1");
  expect_invalid([&] { (void)loop_shaping(static_gain(M1(2)), eye(1), eye(1)); },
                 "loop_shaping: the shaped plant W2 G W1 has no states");
}

}  // namespace test_loop_shaping
}  // namespace flexlab
