// hankel_singular_values (SLICOT AB13AD) and hankel_norm_reduction (SLICOT AB09ED)
// against independent oracles: the published examples (AB13AD.dat / .res,
// AB09ED.dat / .res; the reduced model compared by its transfer function and poles, which
// a similarity does not change), σ = √λ(PQ) from our own Lyapunov / Stein Gramians, the
// stable part's σ of a system assembled from known stable and unstable blocks, and
// Glover's bounds σ_{k+1} ≤ ‖G − G_r‖∞ ≤ 2 Σ_{i>k} σ_i with ‖·‖∞ by a dense frequency sweep
// (a dense complex LU per frequency, refined near the peaks) and by hinf_norm, on random
// continuous and discrete systems, a stiff flexible structure and systems with an
// unstable part; repeated σ and non-minimal systems (the returned order); bad input.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "control/interconnect.h"
#include "control/lyapunov.h"
#include "control/robust/hankel.h"
#include "control/robust/hinf_norm.h"
#include "tests/control/lti_fixtures.h"
#include "tests/control/robust/dense_sweep.h"

namespace flexlab {
namespace test_hankel {

using test::expect_invalid;
using test::M1;
using test::tf_at;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------- oracles

/// σ = √λ(PQ), decreasing, from the Gramians of a stable (A, B, C):
///   continuous AP + PAᵀ + BBᵀ = 0, AᵀQ + QA + CᵀC = 0;
///   discrete   APAᵀ − P + BBᵀ = 0, AᵀQA − Q + CᵀC = 0.
/// λ(PQ) = λ(LᵀQL) with P = LLᵀ (symmetric, so the eigenvalues are real).
VectorXd gramian_hsv(const StateSpace& s) {
  const MatrixXd BB = s.B * s.B.transpose(), CC = s.C.transpose() * s.C;
  MatrixXd P, Q;
  if (s.Ts > 0) {
    P = solve_stein(s.A.transpose(), -BB);  // (Aᵀ)ᵀ P Aᵀ − P = A P Aᵀ − P
    Q = solve_stein(s.A, -CC);
  } else {
    P = solve_lyapunov(s.A.transpose(), -BB);
    Q = solve_lyapunov(s.A, -CC);
  }
  P = 0.5 * (P + P.transpose());
  Q = 0.5 * (Q + Q.transpose());
  const MatrixXd L = Eigen::LLT<MatrixXd>(P).matrixL();
  const MatrixXd M = L.transpose() * Q * L;
  VectorXd l = Eigen::SelfAdjointEigenSolver<MatrixXd>(0.5 * (M + M.transpose())).eigenvalues();
  VectorXd s_(l.size());
  for (Eigen::Index i = 0; i < l.size(); ++i) s_(i) = std::sqrt(std::max(0.0, l(l.size() - 1 - i)));
  return s_;
}

StateSpace negated(StateSpace s) {
  s.C = -s.C;
  s.D = -s.D;
  return s;
}

/// G − G_r (state [x; x_r]).
StateSpace difference(const StateSpace& g, const StateSpace& gr) { return parallel(g, negated(gr)); }

/// A random stable system with poles spread over a decade or two (random real and
/// complex-pair blocks, mixed by a well-conditioned similarity), D random.
StateSpace random_stable(int n, int m, int p, double Ts, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatrixXd J = MatrixXd::Zero(n, n);
  for (int i = 0; i < n;) {
    if (i + 1 < n && u(rng) < 0.5) {
      double re, im;
      if (Ts > 0) {
        const double r = 0.3 + 0.65 * u(rng), th = kPi * u(rng);
        re = r * std::cos(th), im = r * std::sin(th);
      } else {
        re = -std::pow(10.0, -1 + 2 * u(rng)), im = std::pow(10.0, -0.5 + 1.5 * u(rng));
      }
      J(i, i) = J(i + 1, i + 1) = re;
      J(i, i + 1) = im;
      J(i + 1, i) = -im;
      i += 2;
    } else {
      J(i, i) = Ts > 0 ? -0.9 + 1.8 * u(rng) : -std::pow(10.0, -1 + 2 * u(rng));
      i += 1;
    }
  }
  const MatrixXd U = test::random_orthogonal(n, rng), V = test::random_orthogonal(n, rng);
  VectorXd d(n);
  for (int i = 0; i < n; ++i) d(i) = std::exp(-1 + 2 * u(rng));
  const MatrixXd T = U * d.asDiagonal() * V;
  const MatrixXd Ti = T.inverse();
  return StateSpace{T * J * Ti, T * test::randn(n, m, rng), test::randn(p, n, rng) * Ti,
                    test::randn(p, m, rng), Ts};
}

/// x = T x̃ with a random well-conditioned T (cond ≤ e²).
StateSpace similarity(const StateSpace& s, unsigned seed) {
  std::mt19937 rng(seed);
  const Eigen::Index n = s.A.rows();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) d(i) = std::exp(u(rng));
  const MatrixXd T = test::random_orthogonal(n, rng) * d.asDiagonal() * test::random_orthogonal(n, rng);
  const MatrixXd Ti = T.inverse();
  return StateSpace{Ti * s.A * T, Ti * s.B, s.C * T, s.D, s.Ts};
}

void expect_sigma_near(const VectorXd& got, const VectorXd& want, double rel) {
  ASSERT_EQ(got.size(), want.size());
  for (Eigen::Index i = 0; i < got.size(); ++i)
    EXPECT_NEAR(got(i), want(i), rel * want(0)) << "sigma " << i;
}

/// Checks Glover's bounds for one reduction; returns ‖G − G_r‖∞ / Σ_{i>k} σ_i (the
/// one-sum ratio, ≤ 2 by the bound) for the report.
struct BoundCheck {
  double ratio_lower = 0;  // ‖E‖∞ / σ_{k+1}  (≥ 1)
  double ratio_sum = 0;    // ‖E‖∞ / Σ_{i>k} σ_i (≤ 2)
  double sweep_excess = 0; // sweep / hinf_norm − 1 (how far AB13DD stopped below)
};

BoundCheck check_bounds(const StateSpace& g, const HankelReduction& r, double lo, double hi,
                        int points, const std::string& what) {
  const StateSpace e = difference(g, r.reduced);
  const HinfNorm h = hinf_norm(e);
  const double sw = test::dense_sweep(e, lo, hi, points).gain;
  EXPECT_TRUE(std::isfinite(h.norm)) << what;
  // The sweep is a lower bound of the norm and finds its peak. The two agree to 1e-5
  // only: an optimal Hankel-norm error is nearly all-pass (σ̄ flat to ~1e-5 over wide
  // bands), where AB13DD can stop that far below the supremum (control/robust/hinf_norm.h;
  // seen for a discrete case: 4.8e-6).
  EXPECT_LE(sw, h.norm * (1 + 1e-5) + 1e-14 * r.sigma(0)) << what;
  EXPECT_GE(sw, h.norm * (1 - 1e-6) - 1e-14 * r.sigma(0)) << what;
  const double slack = 1e-8 * r.sigma(0);  // rounding in σ and in the norm
  for (double err : {h.norm, sw}) {
    EXPECT_GE(err, r.lower_bound * (1 - 1e-7) - slack) << what;
    EXPECT_LE(err, r.upper_bound * (1 + 1e-7) + slack) << what;
  }
  BoundCheck b;
  if (r.lower_bound > 0) b.ratio_lower = h.norm / r.lower_bound;
  if (r.upper_bound > 0) b.ratio_sum = 2 * h.norm / r.upper_bound;
  if (h.norm > 0) b.sweep_excess = sw / h.norm - 1;
  return b;
}

/// The measured ratios of a group of reductions, printed for the record.
struct Stats {
  double min_lower = 1e300, max_lower = 0, max_sum = 0, max_excess = 0;
  void add(const BoundCheck& b) {
    if (b.ratio_lower > 0) min_lower = std::min(min_lower, b.ratio_lower);
    max_lower = std::max(max_lower, b.ratio_lower);
    max_sum = std::max(max_sum, b.ratio_sum);
    max_excess = std::max(max_excess, b.sweep_excess);
  }
  void print(const char* label) const {
    std::printf("[ ratios   ] %s: ||E||/sigma_{k+1} in [%.4f, %.4f], ||E||/sum_{i>k} sigma_i <= "
                "%.4f (bound 2), sweep/hinf_norm - 1 <= %.1e\n",
                label, min_lower, max_lower, max_sum, max_excess);
  }
};

// The AB13AD / AB09ED example system (AB13AD.dat = AB09ED.dat, read row-wise by the
// example programs): 7 states, 2 inputs, 3 outputs, D = 0.
StateSpace slicot_example() {
  MatrixXd A(7, 7);
  A << -0.04165, 0.0000, 4.9200, -4.9200, 0.0000, 0.0000, 0.0000,  //
      -5.2100, -12.500, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000,     //
      0.0000, 3.3300, -3.3300, 0.0000, 0.0000, 0.0000, 0.0000,      //
      0.5450, 0.0000, 0.0000, 0.0000, -0.5450, 0.0000, 0.0000,      //
      0.0000, 0.0000, 0.0000, 4.9200, -0.04165, 0.0000, 4.9200,     //
      0.0000, 0.0000, 0.0000, 0.0000, -5.2100, -12.500, 0.0000,     //
      0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 3.3300, -3.3300;
  MatrixXd B(7, 2);
  B << 0.0000, 0.0000, 12.500, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000,
      12.500, 0.0000, 0.0000;
  MatrixXd C(3, 7);
  C << 1.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000,  //
      0.0000, 0.0000, 0.0000, 1.0000, 0.0000, 0.0000, 0.0000,   //
      0.0000, 0.0000, 0.0000, 0.0000, 1.0000, 0.0000, 0.0000;
  return StateSpace{A, B, C, MatrixXd::Zero(3, 2), 0};
}

// ---------------------------------------------------------------- AB13AD

TEST(HankelSingularValues, PublishedExampleAB13AD) {
  // AB13AD.dat: ALPHA = 0, DICO = 'C'. AB13AD.res: Hankel norm 2.51388D+00 and
  //   2.5139 2.0846 1.9178 0.7666 0.5473 0.0253 0.0246.
  const HankelSingularValues h = hankel_singular_values(slicot_example());
  EXPECT_EQ(h.unstable, 0);
  const VectorXd printed = (VectorXd(7) << 2.5139, 2.0846, 1.9178, 0.7666, 0.5473, 0.0253, 0.0246).finished();
  ASSERT_EQ(h.sigma.size(), 7);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(h.sigma(i), printed(i), 0.5e-4) << i;
  EXPECT_NEAR(h.sigma(0), 2.51388, 0.5e-5);
  // … and our own Gramians agree to far more digits.
  expect_sigma_near(h.sigma, gramian_hsv(slicot_example()), 1e-10);
}

TEST(HankelSingularValues, MatchGramiansOfRandomStableSystems) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const StateSpace c = random_stable(9, 2, 3, 0, seed);
    const HankelSingularValues h = hankel_singular_values(c);
    EXPECT_EQ(h.unstable, 0);
    expect_sigma_near(h.sigma, gramian_hsv(c), 1e-9);
    const StateSpace d = random_stable(7, 3, 2, 0.05, seed + 10);
    const HankelSingularValues hd = hankel_singular_values(d);  // alpha 0 → the unit circle
    EXPECT_EQ(hd.unstable, 0);
    expect_sigma_near(hd.sigma, gramian_hsv(d), 1e-9);
  }
}

TEST(HankelSingularValues, UnstablePartIsSetAside) {
  // G = diag(G_s, G_u) mixed by a similarity: G_s random stable (6 states, 2×2), G_u with
  // poles 0.5 and 0.2 ± 1j (1×1); the stable part of G is G_s: its σ, 3 unstable states.
  const StateSpace gs = random_stable(6, 2, 2, 0, 31);
  const StateSpace gu{(MatrixXd(3, 3) << 0.5, 0, 0, 0, 0.2, 1, 0, -1, 0.2).finished(),
                      (MatrixXd(3, 1) << 1, 0.5, -1).finished(), (MatrixXd(1, 3) << 1, 2, 0.3).finished(),
                      M1(0.7), 0};
  const StateSpace g = similarity(append(gs, gu), 32);
  const HankelSingularValues h = hankel_singular_values(g);
  EXPECT_EQ(h.unstable, 3);
  expect_sigma_near(h.sigma, gramian_hsv(gs), 1e-9);
  expect_sigma_near(h.sigma, hankel_singular_values(gs).sigma, 1e-9);

  // alpha < 0 moves lightly damped poles (Re = −0.01) to G_u.
  const StateSpace light{(MatrixXd(2, 2) << -0.01, 3, -3, -0.01).finished(), (MatrixXd(2, 1) << 1, 1).finished(),
                         (MatrixXd(1, 2) << 1, 0).finished(), M1(0), 0};
  StateSpace gs_fast = gs;
  gs_fast.A -= 0.2 * MatrixXd::Identity(6, 6);  // all poles Re < −0.2
  const StateSpace g2 = similarity(append(gs_fast, light), 33);
  const HankelSingularValues h2 = hankel_singular_values(g2, -0.1);
  EXPECT_EQ(h2.unstable, 2);
  expect_sigma_near(h2.sigma, gramian_hsv(gs_fast), 1e-9);
  EXPECT_EQ(hankel_singular_values(g2).unstable, 0);  // alpha = 0: all 8 are stable

  // Discrete: poles outside |z| < 0.8 (|z| = 0.9 and 1.2) form G_u at alpha = 0.8.
  const StateSpace ds = random_stable(5, 1, 2, 0.1, 34);
  StateSpace ds_in = ds;
  ds_in.A *= 0.75 / Eigen::EigenSolver<MatrixXd>(ds.A).eigenvalues().cwiseAbs().maxCoeff();
  const StateSpace du{(MatrixXd(2, 2) << 0.9, 0, 0, 1.2).finished(), MatrixXd::Ones(2, 1),
                      MatrixXd::Ones(1, 2), M1(0), 0.1};
  const StateSpace gd = similarity(append(ds_in, du), 35);
  const HankelSingularValues hd = hankel_singular_values(gd, 0.8);
  EXPECT_EQ(hd.unstable, 2);
  expect_sigma_near(hd.sigma, gramian_hsv(ds_in), 1e-9);
  EXPECT_EQ(hankel_singular_values(gd).unstable, 1);  // alpha ≤ 0: the unit circle
}

TEST(HankelSingularValues, StaticGainHasNone) {
  const HankelSingularValues h = hankel_singular_values(static_gain(MatrixXd::Ones(2, 2)));
  EXPECT_EQ(h.sigma.size(), 0);
  EXPECT_EQ(h.unstable, 0);
}

// ---------------------------------------------------------------- AB09ED

TEST(HankelNormReduction, PublishedExampleAB09ED) {
  // AB09ED.dat: NR = 0 with ORDSEL = 'A', TOL1 = 0.1, ALPHA = −0.6: order 5 results
  // (2 states with Re λ ≥ −0.6 kept, 3 stable σ > 0.1). We ask for order 5 directly.
  const StateSpace g = slicot_example();
  const HankelReduction r = hankel_norm_reduction(g, 5, -0.6);
  ASSERT_EQ(num_states(r.reduced), 5);
  EXPECT_EQ(r.unstable, 2);
  const VectorXd printed = (VectorXd(5) << 1.9178, 0.8621, 0.7666, 0.0336, 0.0246).finished();
  ASSERT_EQ(r.sigma.size(), 5);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.sigma(i), printed(i), 0.5e-4) << i;

  // AB09ED.res's reduced model (4 decimals), compared by similarity invariants.
  MatrixXd Ar(5, 5), Br(5, 2), Cr(3, 5), Dr(3, 2);
  Ar << -0.5181, -1.1084, 0.0000, 0.0000, 0.0000,  //
      8.8157, -0.5181, 0.0000, 0.0000, 0.0000,     //
      0.0000, 0.0000, -1.2769, 7.3264, 0.0000,     //
      0.0000, 0.0000, -0.6203, -1.2769, 0.0000,    //
      0.0000, 0.0000, 0.0000, 0.0000, -1.5496;
  Br << -1.2837, 1.2837, -0.7522, 0.7522, 3.2016, 3.2016, -0.7640, -0.7640, 1.3415, -1.3415;
  Cr << -0.1380, -0.6445, -0.6247, -2.0857, -0.8964,  //
      0.6246, 0.0196, 0.0000, 0.0000, 0.6131,         //
      0.1380, 0.6445, -0.6247, -2.0857, 0.8964;
  Dr << 0.0168, -0.0168, 0.0008, -0.0008, -0.0168, 0.0168;
  const StateSpace res{Ar, Br, Cr, Dr, 0};
  // D is unique (not a similarity freedom): to the printed digits.
  EXPECT_LE((r.reduced.D - Dr).cwiseAbs().maxCoeff(), 0.5e-4);
  // Poles: to the printed digits (the products of 4-decimal entries in the 2×2 blocks).
  VectorXcd p_ours = Eigen::EigenSolver<MatrixXd>(r.reduced.A).eigenvalues();
  const VectorXcd p_res = Eigen::EigenSolver<MatrixXd>(Ar).eigenvalues();
  for (Eigen::Index i = 0; i < p_res.size(); ++i) {
    double dmin = 1e300;
    for (Eigen::Index j = 0; j < p_ours.size(); ++j) dmin = std::min(dmin, std::abs(p_res(i) - p_ours(j)));
    EXPECT_LT(dmin, 2e-4) << p_res(i);
  }
  // Transfer matrices at several s: printed entries carry ±5e-5 each.
  for (cd s : {cd(0, 0), cd(0, 0.5), cd(0, 1), cd(0, 3), cd(0, 10), cd(1, 2), cd(-0.3, 4)}) {
    const MatrixXcd a = tf_at(r.reduced, s), b = tf_at(res, s);
    EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-3 * std::max(1.0, b.cwiseAbs().maxCoeff())) << s;
  }
  // The example's error obeys the bounds: 0.0336 ≤ ‖G − G_r‖∞ ≤ 2 (0.0336 + 0.0246).
  EXPECT_NEAR(r.lower_bound, r.sigma(3), 1e-15);
  EXPECT_NEAR(r.upper_bound, 2 * (r.sigma(3) + r.sigma(4)), 1e-15);
  check_bounds(g, r, -3, 3, 3000, "AB09ED example");
}

TEST(HankelNormReduction, GloverBoundsOnRandomStableSystems) {
  Stats st;
  for (unsigned seed : {41u, 42u, 43u}) {
    const StateSpace g = random_stable(8, 2, 2, 0, seed);
    const VectorXd sigma = gramian_hsv(g);
    for (int k = 0; k < 8; ++k) {
      const HankelReduction r = hankel_norm_reduction(g, k);
      ASSERT_EQ(num_states(r.reduced), k) << seed;
      EXPECT_EQ(r.unstable, 0);
      expect_sigma_near(r.sigma, sigma, 1e-9);
      EXPECT_TRUE(is_stable(r.reduced)) << seed << " " << k;
      st.add(check_bounds(g, r, -3, 4, 3000,
                          "seed " + std::to_string(seed) + " k " + std::to_string(k)));
    }
    // Order n: nothing to reduce, G_r = G.
    const HankelReduction full = hankel_norm_reduction(g, 8);
    EXPECT_EQ(full.lower_bound, 0);
    EXPECT_EQ(full.upper_bound, 0);
    EXPECT_LT(hinf_norm(difference(g, full.reduced)).norm, 1e-9 * sigma(0));
  }
  st.print("random continuous");
}

TEST(HankelNormReduction, GloverBoundsOnDiscreteSystems) {
  Stats st;
  for (unsigned seed : {51u, 52u}) {
    const StateSpace g = random_stable(7, 2, 1, 0.01, seed);
    const VectorXd sigma = gramian_hsv(g);
    for (int k : {1, 3, 5}) {
      const HankelReduction r = hankel_norm_reduction(g, k);
      ASSERT_EQ(num_states(r.reduced), k);
      EXPECT_EQ(r.reduced.Ts, 0.01);
      expect_sigma_near(r.sigma, sigma, 1e-9);
      EXPECT_TRUE(is_stable(r.reduced));
      st.add(check_bounds(g, r, 0, 0, 6000, "discrete k " + std::to_string(k)));
    }
  }
  st.print("random discrete");
}

TEST(HankelNormReduction, GloverBoundsOnStiffStructure) {
  // 7 modes 0.5 … 200 rad/s, ζ = 0.02, two displacement sensors: 14 states, entries of
  // A to 4e4; σ span several decades.
  const test::StiffStructure st = test::stiff_structure(7, 0.5, 200, 0.02, 61);
  const StateSpace g{st.A, st.B, st.H, MatrixXd::Zero(2, 1), 0};
  const HankelSingularValues hs = hankel_singular_values(g);
  ASSERT_EQ(hs.unstable, 0);
  expect_sigma_near(hs.sigma, gramian_hsv(g), 1e-8);
  Stats stats;
  for (int k : {2, 4, 6, 8, 10, 12}) {
    const HankelReduction r = hankel_norm_reduction(g, k);
    ASSERT_EQ(num_states(r.reduced), k);
    stats.add(check_bounds(g, r, -2, 4, 8000, "stiff k " + std::to_string(k)));
  }
  stats.print("stiff structure");
}

TEST(HankelNormReduction, UnstablePartIsKept) {
  // G = G_s + G_u (parallel, 2×2), G_u with poles 0.3 ± 0.8j and 0.1, mixed by a
  // similarity.
  const StateSpace gs = random_stable(7, 2, 2, 0, 71);
  const StateSpace gu{(MatrixXd(3, 3) << 0.3, 0.8, 0, -0.8, 0.3, 0, 0, 0, 0.1).finished(),
                      (MatrixXd(3, 2) << 1, 0, 0.5, 1, -1, 0.2).finished(),
                      (MatrixXd(2, 3) << 1, 0, 0.3, 0.2, 1, -0.5).finished(), MatrixXd::Zero(2, 2), 0};
  const StateSpace g = similarity(parallel(gs, gu), 72);
  const VectorXcd pg = Eigen::EigenSolver<MatrixXd>(g.A).eigenvalues();
  Stats stats;
  for (int order : {3, 4, 6, 8}) {
    const HankelReduction r = hankel_norm_reduction(g, order);
    ASSERT_EQ(num_states(r.reduced), order);
    EXPECT_EQ(r.unstable, 3);
    expect_sigma_near(r.sigma, gramian_hsv(gs), 1e-8);
    // Every unstable pole of G is a pole of the reduced model, and the reduced model has
    // exactly 3 unstable poles.
    const VectorXcd pr = Eigen::EigenSolver<MatrixXd>(r.reduced.A).eigenvalues();
    int unstable_r = 0;
    for (Eigen::Index j = 0; j < pr.size(); ++j) unstable_r += pr(j).real() >= 0;
    EXPECT_EQ(unstable_r, 3) << order;
    for (Eigen::Index i = 0; i < pg.size(); ++i) {
      if (pg(i).real() < 0) continue;
      double dmin = 1e300;
      for (Eigen::Index j = 0; j < pr.size(); ++j) dmin = std::min(dmin, std::abs(pg(i) - pr(j)));
      EXPECT_LT(dmin, 1e-10) << pg(i) << " order " << order;
    }
    // The unstable parts cancel in G − G_r: a finite error within the stable part's bounds.
    stats.add(check_bounds(g, r, -3, 4, 3000, "unstable, order " + std::to_string(order)));
  }
  stats.print("with unstable part");
  expect_invalid([&] { hankel_norm_reduction(g, 2); }, "order = 2 is below the 3 alpha-unstable states");
}

TEST(HankelNormReduction, RepeatedSigmaLowersTheOrder) {
  // diag(G1, G1): every σ of G1 twice. AB09ED cuts only between distinct σ, so order 1
  // gives 0 states and order 3 gives 2; the bounds follow the returned order.
  const StateSpace g1{(MatrixXd(2, 2) << -1, 2, -3, -4).finished(), MatrixXd::Ones(2, 1),
                      (MatrixXd(1, 2) << 1, 0.5).finished(), M1(0), 0};
  const VectorXd s1 = gramian_hsv(g1);
  const StateSpace g = similarity(append(g1, g1), 81);
  for (auto [order, expected] : {std::pair{1, 0}, std::pair{3, 2}, std::pair{2, 2}}) {
    const HankelReduction r = hankel_norm_reduction(g, order);
    EXPECT_EQ(num_states(r.reduced), expected) << order;
    ASSERT_EQ(r.sigma.size(), 4);
    EXPECT_NEAR(r.sigma(0), s1(0), 1e-10 * s1(0));
    EXPECT_NEAR(r.sigma(1), s1(0), 1e-10 * s1(0));
    EXPECT_NEAR(r.sigma(2), s1(1), 1e-10 * s1(0));
    EXPECT_NEAR(r.sigma(3), s1(1), 1e-10 * s1(0));
    EXPECT_NEAR(r.lower_bound, r.sigma(expected), 1e-15);
    check_bounds(g, r, -3, 3, 2000, "repeated, order " + std::to_string(order));
  }
}

TEST(HankelNormReduction, NonMinimalSystemReturnsItsMinimalOrder) {
  // A 4-state system with one uncontrollable mode (B's row zero in modal coordinates):
  // asking for all 4 states returns a minimal realization with 3, same transfer matrix.
  const StateSpace base = random_stable(3, 1, 2, 0, 91);
  MatrixXd A = MatrixXd::Zero(4, 4);
  A.topLeftCorner(3, 3) = base.A;
  A(3, 3) = -2;
  A(0, 3) = 0.7;  // the extra mode feeds the others, but nothing feeds it
  const MatrixXd B = (MatrixXd(4, 1) << base.B, 0).finished();
  const MatrixXd C = (MatrixXd(2, 4) << base.C, MatrixXd::Ones(2, 1)).finished();
  const StateSpace g = similarity(StateSpace{A, B, C, base.D, 0}, 92);
  const HankelReduction r = hankel_norm_reduction(g, 4);
  EXPECT_EQ(num_states(r.reduced), 3);
  ASSERT_EQ(r.sigma.size(), 4);
  EXPECT_LT(r.sigma(3), 1e-10 * r.sigma(0));
  for (cd s : {cd(0, 0), cd(0, 1), cd(0, 10), cd(2, -1)})
    EXPECT_LE((tf_at(r.reduced, s) - tf_at(base, s)).cwiseAbs().maxCoeff(), 1e-9) << s;
}

TEST(HankelNormReduction, StaticGainAndZeroOrder) {
  const StateSpace k = static_gain(MatrixXd::Ones(2, 3));
  const HankelReduction r = hankel_norm_reduction(k, 0);
  EXPECT_EQ(num_states(r.reduced), 0);
  EXPECT_EQ(r.reduced.D, k.D);
  EXPECT_EQ(r.sigma.size(), 0);
  // Order 0 of a stable system: a constant D_r with ‖G − D_r‖∞ ≤ 2 Σ σ.
  const StateSpace g = random_stable(4, 1, 1, 0, 95);
  const HankelReduction r0 = hankel_norm_reduction(g, 0);
  EXPECT_EQ(num_states(r0.reduced), 0);
  check_bounds(g, r0, -3, 3, 2000, "order 0");
}

TEST(HankelNormReduction, BadArguments) {
  const StateSpace g = random_stable(4, 1, 1, 0, 99);
  expect_invalid([&] { hankel_norm_reduction(g, 5); }, "hankel_norm_reduction: order = 5 is out of range");
  expect_invalid([&] { hankel_norm_reduction(g, -1); }, "hankel_norm_reduction: order = -1");
  expect_invalid([&] { hankel_norm_reduction(g, 2, 0.5); }, "hankel_norm_reduction: alpha = 0.5");
  expect_invalid([&] { hankel_norm_reduction(g, 2, std::nan("")); }, "hankel_norm_reduction: alpha");
  expect_invalid([&] { hankel_singular_values(g, 0.1); }, "hankel_singular_values: alpha = 0.1");
  expect_invalid([&] { hankel_singular_values(g, std::numeric_limits<double>::infinity()); },
                 "hankel_singular_values: alpha");
  StateSpace gd = random_stable(4, 1, 1, 0.1, 98);
  expect_invalid([&] { hankel_singular_values(gd, 1.5); }, "hankel_singular_values: alpha = 1.5");
  expect_invalid([&] { hankel_norm_reduction(gd, 1, 1.5); }, "hankel_norm_reduction: alpha = 1.5");
  // Poles at 1 and −1 ± 2j with alpha = 0: 1 unstable state kept, order 0 is too small.
  const StateSpace u{(MatrixXd(3, 3) << 1, 0, 0, 0, -1, 2, 0, -2, -1).finished(), MatrixXd::Ones(3, 1),
                     MatrixXd::Ones(1, 3), M1(0), 0};
  expect_invalid([&] { hankel_norm_reduction(u, 0); }, "order = 0 is below the 1 alpha-unstable");
  StateSpace bad = g;
  bad.A(1, 2) = std::nan("");
  expect_invalid([&] { hankel_singular_values(bad); }, "hankel_singular_values: sys.A");
  expect_invalid([&] { hankel_norm_reduction(bad, 1); }, "hankel_norm_reduction: sys.A");
  bad = g;
  bad.C = MatrixXd::Ones(1, 3);
  expect_invalid([&] { hankel_norm_reduction(bad, 1); }, "sys.C");
}

}  // namespace test_hankel
}  // namespace flexlab
