// StateSpace: validation naming the matrix, dimensions, poles against known roots,
// stability (continuous and discrete), DC gain against closed forms (first order,
// similarity-transformed diagonal MIMO, the stiff structure's static deflection
// H K⁻¹ F), and the singular (integrator) case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/state_space.h"
#include "lti_fixtures.h"

namespace flexlab {
namespace test_lti_state_space {

using test::M1;
using test::expect_invalid;

using Eigen::MatrixXd;
using Eigen::VectorXd;

// K/(τs + 1): A = −1/τ, B = K/τ, C = 1.
StateSpace first_order(double K, double tau, double D = 0) {
  return state_space(M1(-1 / tau), M1(K / tau), M1(1), M1(D));
}

TEST(LtiStateSpace, ValidationNamesTheMatrix) {
  const StateSpace ok = first_order(2, 0.5);
  EXPECT_NO_THROW(validate(ok, "here"));
  StateSpace s = ok;
  s.B = MatrixXd::Ones(2, 1);
  expect_invalid([&] { validate(s, "here"); }, "here: sys.B is 2x1, expected 1x1");
  s = ok;
  s.C = MatrixXd::Ones(1, 3);
  expect_invalid([&] { validate(s, "here", "plant"); }, "plant.C is 1x3");
  s = ok;
  s.A = MatrixXd::Ones(1, 2);
  expect_invalid([&] { validate(s, "here"); }, "sys.A must be square");
  s = ok;
  s.D = MatrixXd(0, 0);
  expect_invalid([&] { validate(s, "here"); }, "sys.D is 0x0");
  s = ok;
  s.C(0, 0) = NAN;
  expect_invalid([&] { validate(s, "here"); }, "sys.C has a non-finite entry");
  s = ok;
  s.D(0, 0) = INFINITY;
  expect_invalid([&] { validate(s, "here"); }, "sys.D has a non-finite entry");
  s = ok;
  s.Ts = -1e-3;
  expect_invalid([&] { validate(s, "here"); }, "sys.Ts must be finite and >= 0");
  s.Ts = NAN;
  expect_invalid([&] { validate(s, "here"); }, "sys.Ts");
  expect_invalid([&] { state_space(M1(1), MatrixXd::Ones(1, 2), M1(1), M1(0)); },
                 "state_space: sys.B is 1x2");
  expect_invalid([&] { (void)poles(s); }, "poles: sys.Ts");
  expect_invalid([&] { (void)dc_gain(s); }, "dc_gain: sys.Ts");
}

TEST(LtiStateSpace, DimensionsAndStaticGain) {
  const StateSpace s = state_space(MatrixXd::Identity(3, 3) * -1, MatrixXd::Ones(3, 2),
                                   MatrixXd::Ones(4, 3), MatrixXd::Zero(4, 2), 0.01);
  EXPECT_EQ(num_states(s), 3);
  EXPECT_EQ(num_inputs(s), 2);
  EXPECT_EQ(num_outputs(s), 4);
  EXPECT_TRUE(is_discrete(s));
  const MatrixXd K = (MatrixXd(2, 3) << 1, 2, 3, 4, 5, 6).finished();
  const StateSpace g = static_gain(K);
  EXPECT_EQ(num_states(g), 0);
  EXPECT_EQ(num_inputs(g), 3);
  EXPECT_EQ(num_outputs(g), 2);
  EXPECT_FALSE(is_discrete(g));
  EXPECT_EQ(poles(g).size(), 0);
  EXPECT_TRUE(is_stable(g));
  EXPECT_EQ(dc_gain(g), K);
}

TEST(LtiStateSpace, PolesAreTheRootsOfTheCharacteristicPolynomial) {
  // Companion form of (s + 1)(s + 2)(s + 3) = s³ + 6s² + 11s + 6.
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, 0, 0, 1, -6, -11, -6).finished();
  const StateSpace s = state_space(A, MatrixXd::Ones(3, 1), MatrixXd::Ones(1, 3), M1(0));
  VectorXd re = poles(s).real();
  std::sort(re.data(), re.data() + re.size());
  EXPECT_NEAR(re(0), -3, 1e-12);
  EXPECT_NEAR(re(1), -2, 1e-12);
  EXPECT_NEAR(re(2), -1, 1e-12);
  EXPECT_LT(poles(s).imag().cwiseAbs().maxCoeff(), 1e-12);
  // Oscillator ωn = 3, ζ = 0.1: −ζωn ± jωn√(1 − ζ²).
  const MatrixXd Ao = (MatrixXd(2, 2) << 0, 1, -9, -0.6).finished();
  const Eigen::VectorXcd p = poles(state_space(Ao, MatrixXd::Ones(2, 1), MatrixXd::Ones(1, 2), M1(0)));
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(p(i).real(), -0.3, 1e-12);
    EXPECT_NEAR(std::abs(p(i).imag()), 3 * std::sqrt(1 - 0.01), 1e-12);
  }
}

TEST(LtiStateSpace, StabilityContinuousAndDiscrete) {
  const MatrixXd b = MatrixXd::Ones(2, 1), c = MatrixXd::Ones(1, 2), d = M1(0);
  // continuous
  EXPECT_TRUE(is_stable(state_space((MatrixXd(2, 2) << -1, 5, 0, -1e-3).finished(), b, c, d)));
  EXPECT_FALSE(is_stable(state_space((MatrixXd(2, 2) << -1, 5, 0, 1e-3).finished(), b, c, d)));
  EXPECT_FALSE(is_stable(state_space((MatrixXd(2, 2) << 0, 1, 0, 0).finished(), b, c, d)));  // double integrator
  EXPECT_FALSE(is_stable(state_space((MatrixXd(2, 2) << 0, 1, -4, 0).finished(), b, c, d)));  // undamped
  // discrete: rotation by 0.3 rad with radius r
  auto rot = [](double r) {
    return (MatrixXd(2, 2) << r * std::cos(0.3), -r * std::sin(0.3), r * std::sin(0.3),
            r * std::cos(0.3))
        .finished();
  };
  EXPECT_TRUE(is_stable(state_space(rot(0.999), b, c, d, 0.01)));
  EXPECT_FALSE(is_stable(state_space(rot(1.0), b, c, d, 0.01)));
  EXPECT_FALSE(is_stable(state_space(rot(1.001), b, c, d, 0.01)));
  // as continuous systems: λ = ±0.5 e^{±0.3j}, Re λ = ±0.5 cos 0.3
  EXPECT_FALSE(is_stable(state_space(rot(0.5), b, c, d)));
  EXPECT_TRUE(is_stable(state_space(-rot(0.5), b, c, d)));
}

TEST(LtiStateSpace, DcGainFirstOrderContinuousAndDiscrete) {
  EXPECT_NEAR(dc_gain(first_order(2.5, 0.2))(0, 0), 2.5, 1e-14);
  EXPECT_NEAR(dc_gain(first_order(2.5, 0.2, -0.75))(0, 0), 1.75, 1e-14);
  // Discrete ZOH model of the same: a = e^{−Ts/τ}, b = (1 − a)K: gain b/(1 − a) + D = K + D.
  const double a = std::exp(-0.01 / 0.2);
  const StateSpace d = state_space(M1(a), M1((1 - a) * 2.5), M1(1), M1(0.5), 0.01);
  EXPECT_NEAR(dc_gain(d)(0, 0), 3.0, 1e-13);
  // Second order ωn²/(s² + 2ζωn s + ωn²): unit DC gain.
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, -400, -2).finished();
  EXPECT_NEAR(dc_gain(state_space(A, (MatrixXd(2, 1) << 0, 400).finished(),
                                  (MatrixXd(1, 2) << 1, 0).finished(), M1(0)))(0, 0),
              1.0, 1e-14);
}

TEST(LtiStateSpace, DcGainIsInvariantUnderSimilarity) {
  // Diagonal MIMO: states decoupled with poles −p_i, y = C x: G(0) = C diag(1/p) B + D.
  // A random similarity x = T z hides the structure; the known answer stays.
  std::mt19937 rng(3);
  const VectorXd p = (VectorXd(4) << 0.5, 2, 7, 40).finished();
  const MatrixXd B = test::randn(4, 2, rng), C = test::randn(3, 4, rng), D = test::randn(3, 2, rng);
  MatrixXd expected = D;
  for (int i = 0; i < 4; ++i) expected += C.col(i) * B.row(i) / p(i);
  const MatrixXd T = test::randn(4, 4, rng) + 3 * MatrixXd::Identity(4, 4);
  const MatrixXd Ti = T.inverse();
  const StateSpace s = state_space(Ti * MatrixXd((-p).asDiagonal()) * T, Ti * B, C * T, D);
  EXPECT_LT((dc_gain(s) - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
}

TEST(LtiStateSpace, DcGainOfTheStiffStructureIsTheStaticDeflection) {
  // Static deflection under the force pattern f: q = K⁻¹ f with K⁻¹ = Φ diag(1/ω²) Φᵀ,
  // y = H q; Φ is rebuilt from the fixture's seed. K (entries to 1e10) rounded to
  // doubles defines its slow modes only to δ(ω_k²) ≈ ε·ω_max², so the answer itself
  // is uncertain by Σ_k |r_k| δ/ω_k⁴ (r_k = HΦ_k·(Φᵀf)_k); dc_gain must be within that
  // first-order bound (the worst case; the actual error is far smaller).
  const unsigned seed = 11;
  const double eps = std::numeric_limits<double>::epsilon();
  const test::StiffStructure s = test::stiff_structure(25, 0.1, 1e5, 0.01, seed);
  const MatrixXd& Phi = s.Phi;
  const VectorXd bm = Phi.transpose() * s.B.bottomRows(25);
  const MatrixXd HPhi = s.H.leftCols(25) * Phi;
  const VectorXd w2 = s.omega.array().square().matrix();
  const VectorXd expected = HPhi * bm.cwiseQuotient(w2);
  const double delta = eps * w2.maxCoeff();
  double bound = 0;
  for (int k = 0; k < 25; ++k) bound += HPhi.col(k).norm() * std::abs(bm(k)) * delta / (w2(k) * w2(k));
  const MatrixXd g = dc_gain(state_space(s.A, s.B, s.H, MatrixXd::Zero(2, 1)));
  const double err = (g.col(0) - expected).norm();
  EXPECT_LT(err, bound);
  EXPECT_LT(err, 1e-3 * expected.norm());
}

TEST(LtiStateSpace, DcGainOfAnIntegratorThrows) {
  expect_invalid([] { (void)dc_gain(state_space(M1(0), M1(1), M1(1), M1(0))); },
                 "dc_gain: sys.A has a pole at s = 0");
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, -3).finished();  // 1/(s(s+3))
  expect_invalid([&] {
    (void)dc_gain(state_space(A, (MatrixXd(2, 1) << 0, 1).finished(),
                              (MatrixXd(1, 2) << 1, 0).finished(), M1(0)));
  }, "integrator");
  // discrete accumulator x⁺ = x + u: pole at z = 1
  expect_invalid([] { (void)dc_gain(state_space(M1(1), M1(1), M1(1), M1(0), 0.1)); }, "z = 1");
}

}  // namespace test_lti_state_space
}  // namespace flexlab
