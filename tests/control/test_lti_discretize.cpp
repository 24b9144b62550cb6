// c2d_zoh against closed forms (first order, double integrator, and the stiff
// 50-state structure mode by mode: each mode's 2x2 e^{A Ts} and ∫e^{As}ds b in closed
// form, mapped back through the mode shapes); c2d_tustin against the bilinear
// transfer function ((Ts/2)(z+1)/(z−1) for 1/s, the warped frequency
// G_d(e^{jωTs}) = G(j(2/Ts)tan(ωTs/2)), exact match at the prewarp frequency);
// d2c_tustin back to 1/s; argument errors.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "control/discretize.h"
#include "control/eigenvalues.h"
#include "lti_fixtures.h"

namespace flexlab {
namespace test_lti_discretize {

using test::M1;
using test::expect_invalid;
using test::tf_at;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

double rel(const MatrixXd& X, const MatrixXd& ref) { return (X - ref).norm() / ref.norm(); }

TEST(LtiDiscretize, ZohFirstOrderClosedForm) {
  // K/(τs + 1), K = 3, τ = 0.2 s: a = e^{−Ts/τ}, b = (1 − a)K.
  const double K = 3, tau = 0.2;
  const StateSpace c{M1(-1 / tau), M1(K / tau), M1(1), M1(0.25), 0};
  for (double Ts : {1e-4, 1e-2, 0.5, 5.0}) {
    const StateSpace d = c2d_zoh(c, Ts);
    const double a = std::exp(-Ts / tau);
    EXPECT_NEAR(d.A(0, 0), a, 1e-15);
    EXPECT_NEAR(d.B(0, 0), (1 - a) * K, 1e-14 * K);
    EXPECT_EQ(d.C(0, 0), 1);
    EXPECT_EQ(d.D(0, 0), 0.25);
    EXPECT_EQ(d.Ts, Ts);
  }
}

TEST(LtiDiscretize, ZohDoubleIntegratorClosedForm) {
  const StateSpace c{(MatrixXd(2, 2) << 0, 1, 0, 0).finished(), (MatrixXd(2, 1) << 0, 1).finished(),
                     (MatrixXd(1, 2) << 1, 0).finished(), M1(0), 0};
  for (double Ts : {1e-3, 0.1, 2.0}) {
    const StateSpace d = c2d_zoh(c, Ts);
    const MatrixXd Ad = (MatrixXd(2, 2) << 1, Ts, 0, 1).finished();
    const MatrixXd Bd = (MatrixXd(2, 1) << Ts * Ts / 2, Ts).finished();
    EXPECT_LT((d.A - Ad).cwiseAbs().maxCoeff(), 1e-15 * (1 + Ts));
    EXPECT_LT((d.B - Bd).cwiseAbs().maxCoeff(), 1e-15 * (1 + Ts * Ts));
  }
}

TEST(LtiDiscretize, ZohStaticGainKeepsD) {
  const StateSpace g = static_gain((MatrixXd(1, 2) << 2, -1).finished());
  const StateSpace d = c2d_zoh(g, 0.1);
  EXPECT_EQ(d.A.rows(), 0);
  EXPECT_EQ(d.D, g.D);
  EXPECT_EQ(d.Ts, 0.1);
}

// The stiff structure decouples into modes q = Φη: η̈ + 2ζω η̇ + ω² η = b̃ u, b̃ = Φᵀ f.
// Per mode (σ = ζω, ω_d = ω√(1−ζ²)), with e^{−σT}:
//   e^{A_k T} = e^{−σT} [cos + (σ/ω_d) sin,  sin/ω_d;  −(ω²/ω_d) sin,  cos − (σ/ω_d) sin]
//   Γ_k = ∫₀^T e^{A_k s} ds [0; 1] = [(1 − a11)/ω²;  a12]
// (1 − a11 is formed in long double: it is ~ω²T²/2 for the slow modes).
struct ModalZoh {
  MatrixXd Ad, Bd;
};

/// (1 − a11(T))/ω² = η(T) for η̈ + 2σ η̇ + ω² η = 1, η(0) = η̇(0) = 0, by its Taylor
/// series (for ωT < 1, where the closed form cancels: 1 − a11 ≈ ω²T²/2):
/// η = Σ a_k T^k, a_2 = 1/2, (k+2)(k+1) a_{k+2} = −2σ(k+1) a_{k+1} − ω² a_k.
long double gamma1_series(long double w, long double sg, long double T) {
  long double a0 = 0, a1 = 0.5L, Tk = T * T;  // a_k, a_{k+1} with k = 1
  long double sum = a1 * Tk;
  for (int k = 1; k < 60; ++k) {  // ωT < 1: terms fall like (ωT)^k/k!
    const long double a2 = (-2 * sg * (k + 1) * a1 - w * w * a0) / ((k + 2.0L) * (k + 1.0L));
    Tk *= T;
    sum += a2 * Tk;
    a0 = a1;
    a1 = a2;
  }
  return sum;
}

ModalZoh modal_zoh(const MatrixXd& Phi, const VectorXd& w, double zeta, const VectorXd& f,
                   double T) {
  const Eigen::Index k = w.size();
  const VectorXd bm = Phi.transpose() * f;
  VectorXd a11(k), a12(k), a21(k), a22(k), g1(k), g2(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    const long double om = w(i), sg = zeta * om, wd = om * std::sqrt(1.0L - zeta * zeta);
    const long double e = std::exp(-sg * T), c = std::cos(wd * T), s = std::sin(wd * T);
    const long double x11 = e * (c + sg / wd * s);
    a11(i) = double(x11);
    a12(i) = double(e * s / wd);
    a21(i) = double(-om * om * e * s / wd);
    a22(i) = double(e * (c - sg / wd * s));
    g1(i) = double(om * T < 1 ? gamma1_series(om, sg, T) : (1.0L - x11) / (om * om)) * bm(i);
    g2(i) = a12(i) * bm(i);
  }
  ModalZoh z;
  z.Ad.resize(2 * k, 2 * k);
  z.Ad.topLeftCorner(k, k) = Phi * a11.asDiagonal() * Phi.transpose();
  z.Ad.topRightCorner(k, k) = Phi * a12.asDiagonal() * Phi.transpose();
  z.Ad.bottomLeftCorner(k, k) = Phi * a21.asDiagonal() * Phi.transpose();
  z.Ad.bottomRightCorner(k, k) = Phi * a22.asDiagonal() * Phi.transpose();
  z.Bd.resize(2 * k, 1);
  z.Bd.topRows(k) = Phi * g1;
  z.Bd.bottomRows(k) = Phi * g2;
  return z;
}

TEST(LtiDiscretize, ZohStiff50StatesAgainstModalClosedForm) {
  // 25 modes 0.1 … 1e5 rad/s (entries of A up to 1e10), ζ = 0.01. Ts = 1 ms puts
  // ω_max·Ts = 100 (the fast modes decay by e^{-1} per period), and Ts = 20 µs keeps
  // every mode resolved. Each n/2 × n/2 block is compared relative to its own size.
  const unsigned seed = 9;
  const double zeta = 0.01;
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, zeta, seed);
  const MatrixXd& Phi = s.Phi;
  const StateSpace c{s.A, s.B, s.H, MatrixXd::Zero(2, 1), 0};
  for (double Ts : {1e-3, 2e-5}) {
    const StateSpace d = c2d_zoh(c, Ts);
    const ModalZoh ref = modal_zoh(Phi, s.omega, zeta, s.B.bottomRows(25), Ts);
    for (int bi = 0; bi < 2; ++bi)
      for (int bj = 0; bj < 2; ++bj) {
        const MatrixXd X = d.A.block(25 * bi, 25 * bj, 25, 25);
        const MatrixXd R = ref.Ad.block(25 * bi, 25 * bj, 25, 25);
        EXPECT_LT(rel(X, R), 1e-11) << "Ts " << Ts << " Ad block " << bi << bj;
      }
    EXPECT_LT(rel(d.B.topRows(25), ref.Bd.topRows(25)), 1e-11) << "Ts " << Ts;
    EXPECT_LT(rel(d.B.bottomRows(25), ref.Bd.bottomRows(25)), 1e-11) << "Ts " << Ts;
    EXPECT_EQ(d.C, c.C);
  }
}

TEST(LtiDiscretize, TustinIntegratorIsTrapezoidal) {
  // 1/s → (Ts/2)(z + 1)/(z − 1).
  const StateSpace integ{M1(0), M1(1), M1(1), M1(0), 0};
  const double Ts = 0.05;
  const StateSpace d = c2d_tustin(integ, Ts);
  EXPECT_EQ(d.Ts, Ts);
  for (cd z : {cd(0.3, 0.8), cd(-0.5, 0.1), cd(2.0, -1.0), std::polar(1.0, 0.7)}) {
    const cd expected = Ts / 2 * (z + 1.0) / (z - 1.0);
    EXPECT_LT(std::abs(tf_at(d, z)(0, 0) - expected), 1e-14 * std::abs(expected)) << z;
  }
}

TEST(LtiDiscretize, TustinFirstOrderPoleWarpingAndPrewarp) {
  const double K = 2, tau = 0.1, Ts = 0.02;
  const StateSpace c{M1(-1 / tau), M1(K / tau), M1(1), M1(0.3), 0};
  auto G = [&](cd s) { return K / (tau * s + 1.0) + 0.3; };
  const StateSpace d = c2d_tustin(c, Ts);
  // pole s = −1/τ ↦ z = (1 + sTs/2)/(1 − sTs/2)
  EXPECT_NEAR(d.A(0, 0), (1 - Ts / (2 * tau)) / (1 + Ts / (2 * tau)), 1e-15);
  // frequency warping: G_d(e^{jωTs}) = G(j (2/Ts) tan(ωTs/2))
  for (double w : {0.1, 5.0, 40.0, 150.0}) {
    const cd gd = tf_at(d, std::polar(1.0, w * Ts))(0, 0);
    const cd gc = G(cd(0, 2 / Ts * std::tan(w * Ts / 2)));
    EXPECT_LT(std::abs(gd - gc), 1e-13 * std::abs(gc)) << w;
  }
  // prewarped at ω_p: exact there, not elsewhere
  const double wp = 60;
  const StateSpace dp = c2d_tustin(c, Ts, wp);
  EXPECT_LT(std::abs(tf_at(dp, std::polar(1.0, wp * Ts))(0, 0) - G(cd(0, wp))), 1e-13);
  EXPECT_GT(std::abs(tf_at(d, std::polar(1.0, wp * Ts))(0, 0) - G(cd(0, wp))), 1e-3);
  // as Ts → 0 the state keeps its meaning: Bd ≈ Ts B, Cd ≈ C
  const StateSpace fine = c2d_tustin(c, 1e-6);
  EXPECT_NEAR(fine.B(0, 0) / 1e-6, K / tau, 1e-4);
  EXPECT_NEAR(fine.C(0, 0), 1.0, 1e-5);
}

TEST(LtiDiscretize, TustinStiffStructureAgainstModalResponse) {
  // G(s) = H Φ diag(1/(s² + 2ζωs + ω²)) Φᵀ f in closed form; the bilinear model must
  // reproduce it at the warped frequency, and map every pole inside the unit circle.
  // As in the frequency-response test, the slow resonances of a physical-coordinate
  // model are only defined to δ(ω_k²) ≈ ε·ω_max²: the error is held to the first-order
  // bound Σ_k |r_k| δ/|den_k|², and to 1e-10 relative away from the slow modes
  // (1e-11 relative floor: the complex LU of zI − Ad used for the check).
  const unsigned seed = 4;
  const double zeta = 0.01, Ts = 1e-3, eps = std::numeric_limits<double>::epsilon();
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, zeta, seed);
  const MatrixXd& Phi = s.Phi;
  const VectorXd bm = Phi.transpose() * s.B.bottomRows(25);
  const MatrixXd HPhi = s.H.leftCols(25) * Phi;
  const double delta = eps * s.omega.maxCoeff() * s.omega.maxCoeff();
  const StateSpace d = c2d_tustin(StateSpace{s.A, s.B, s.H, MatrixXd::Zero(2, 1), 0}, Ts);
  EXPECT_LT(eigenvalues(d.A).cwiseAbs().maxCoeff(), 1.0);
  for (double w : {0.05, 0.1, 0.3, 3.0, 200.0, 1000.0, 2500.0}) {
    const double wc = 2 / Ts * std::tan(w * Ts / 2);
    Eigen::VectorXcd q(25);
    double bound = 0;
    for (int i = 0; i < 25; ++i) {
      const double wk = s.omega(i);
      const cd den(wk * wk - wc * wc, 2 * zeta * wk * wc);
      q(i) = bm(i) / den;
      bound += HPhi.col(i).norm() * std::abs(bm(i)) * delta / std::norm(den);
    }
    const Eigen::VectorXcd gc = HPhi.cast<cd>() * q;
    const Eigen::VectorXcd gd = tf_at(d, std::polar(1.0, w * Ts)).col(0);
    EXPECT_LT((gd - gc).norm(), bound + 1e-11 * gc.norm()) << w;
    if (w >= 200) {
      EXPECT_LT((gd - gc).norm(), 1e-10 * gc.norm()) << w;
    }
  }
}

TEST(LtiDiscretize, D2cTustinOfTheTrapezoidalIntegratorIsOneOverS) {
  // (Ts/2)(z + 1)/(z − 1) = Ts/(z − 1) + Ts/2: A = 1, B = 1, C = Ts, D = Ts/2.
  const double Ts = 0.01;
  const StateSpace d{M1(1), M1(1), M1(Ts), M1(Ts / 2), Ts};
  const StateSpace c = d2c_tustin(d);
  EXPECT_EQ(c.Ts, 0);
  for (cd s : {cd(0.5, 1), cd(-2, 30), cd(0, 7)}) {
    const Eigen::MatrixXcd g = tf_at(c, s);
    EXPECT_LT(std::abs(g(0, 0) - 1.0 / s), 1e-12 * std::abs(1.0 / s)) << s;
  }
  // and back, prewarped: G(jω) recovered at every frequency after the round trip
  const StateSpace osc{(MatrixXd(2, 2) << 0, 1, -100, -1).finished(),
                       (MatrixXd(2, 1) << 0, 100).finished(), (MatrixXd(1, 2) << 1, 0).finished(),
                       M1(0.1), 0};
  const StateSpace back = d2c_tustin(c2d_tustin(osc, 0.05, 10.0), 10.0);
  for (double w : {1.0, 10.0, 33.0}) {
    const cd s(0, w);
    const cd expected = 100.0 / (s * s + s + 100.0) + 0.1;
    EXPECT_LT(std::abs(tf_at(back, s)(0, 0) - expected), 1e-12 * std::abs(expected));
  }
}

TEST(LtiDiscretize, BadArgumentsThrowNamingThem) {
  const StateSpace c{M1(-1), M1(1), M1(1), M1(0), 0};
  const StateSpace d{M1(0.5), M1(1), M1(1), M1(0), 0.1};
  expect_invalid([&] { (void)c2d_zoh(d, 0.1); }, "c2d_zoh: sys is already discrete");
  expect_invalid([&] { (void)c2d_tustin(d, 0.1); }, "c2d_tustin: sys is already discrete");
  expect_invalid([&] { (void)d2c_tustin(c); }, "d2c_tustin: sys is continuous");
  for (double Ts : {0.0, -0.1, double(NAN), double(INFINITY)}) {
    expect_invalid([&] { (void)c2d_zoh(c, Ts); }, "c2d_zoh: Ts must be");
    expect_invalid([&] { (void)c2d_tustin(c, Ts); }, "c2d_tustin: Ts must be");
  }
  expect_invalid([&] { (void)c2d_tustin(c, 0.1, std::numbers::pi / 0.1); }, "prewarp_rad_s");
  expect_invalid([&] { (void)c2d_tustin(c, 0.1, -1.0); }, "prewarp_rad_s");
  expect_invalid([&] { (void)c2d_tustin(c, 0.1, NAN); }, "prewarp_rad_s");
  // pole at s = 2/Ts
  expect_invalid([&] { (void)c2d_tustin(StateSpace{M1(20), M1(1), M1(1), M1(0), 0}, 0.1); },
                 "pole at s = alpha");
  // pole at z = −1
  expect_invalid([&] { (void)d2c_tustin(StateSpace{M1(-1), M1(1), M1(1), M1(0), 0.1}); },
                 "pole at z = -1");
  // e^{A Ts} overflows
  expect_invalid([&] { (void)c2d_zoh(StateSpace{M1(1e3), M1(1), M1(1), M1(0), 0}, 10.0); },
                 "overflowed");
  StateSpace bad = c;
  bad.B = MatrixXd::Ones(2, 1);
  expect_invalid([&] { (void)c2d_zoh(bad, 0.1); }, "c2d_zoh: sys.B is 2x1");
}

}  // namespace test_lti_discretize
}  // namespace flexlab
