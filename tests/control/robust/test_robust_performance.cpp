// robust_performance (control/robust/robust_performance.h): for one output the μ of
// robust performance has the closed form ℓ|T| + |W_p S| (Skogestad & Postlethwaite,
// § 7.5: RP ⇔ |w_P S| + |w_I T| < 1); for two outputs μ_RP lies between the larger of
// μ_RS and σ̄(N22) and σ̄(N); the envelope covers each member by construction and is
// the member's own relative error for a one-member family.
#include <gtest/gtest.h>

#include <cmath>

#include "control/frequency_response.h"
#include "control/interconnect.h"
#include "control/robust/mu_bound.h"
#include "control/robust/robust_performance.h"
#include "control/robust/uncertainty_weight.h"
#include "control/transfer_function.h"
#include "tests/control/lti_fixtures.h"

namespace flexlab {
namespace test_robust_performance {

using cd = std::complex<double>;

TEST(RobustPerformance, SisoMuIsTheSumOfWeightedTAndS) {
  const StateSpace G = transfer_function({4}, {1, 0.6, 4});   // a resonance at 2 rad/s
  const StateSpace K = transfer_function({0.5, 0.5}, {1, 0.01});
  const StateSpace Gp = transfer_function({4.8}, {1, 0.66, 4.84});  // stiffer and heavier-gained
  const StateSpace Wp = transfer_function({0.5, 0.25}, {1, 0.005});
  const UncertaintyEnvelope env = relative_uncertainty(G, {Gp}, logspace(-2, 2, 120));
  const RobustPerformance r = robust_performance(G, K, env, Wp, StateSpace{});
  for (Eigen::Index i = 0; i < r.omega.size(); ++i) {
    const cd s(0, r.omega(i));
    const cd g = test::tf_at(G, s)(0, 0), k = test::tf_at(K, s)(0, 0), gp = test::tf_at(Gp, s)(0, 0);
    const cd S = 1.0 / (1.0 + g * k), T = g * k * S;
    const double ell = std::abs(gp - g) / std::abs(g);
    EXPECT_NEAR(env.ell(i), ell, 1e-9 * ell);
    const double want = ell * std::abs(T) + std::abs(test::tf_at(Wp, s)(0, 0) * S);
    EXPECT_NEAR(r.mu_rp(i), want, 1e-4 * want) << r.omega(i);
    EXPECT_NEAR(r.mu_rs(i), ell * std::abs(T), 1e-12 * (1 + ell));
  }
  // The grid holds G's and G_p's resonances (Im λ = √(4 − 0.09), √(4.84 − 0.1089)).
  auto has = [&](double w) { return (r.omega.array() - w).abs().minCoeff() < 1e-9; };
  EXPECT_TRUE(has(std::sqrt(4 - 0.09)));
  EXPECT_TRUE(has(std::sqrt(4.84 - 0.1089)));
}

TEST(RobustPerformance, TwoOutputMuLiesBetweenItsBlocksAndTheNorm) {
  Eigen::MatrixXd A(3, 3);
  A << -1, 3, 0, -3, -1, 0, 0, 0, -5;
  const StateSpace G = state_space(A, Eigen::Vector3d(0, 1, 1), (Eigen::MatrixXd(2, 3) << 1, 0, 1, 0, 1, 0).finished(),
                                   Eigen::MatrixXd::Zero(2, 1));
  StateSpace Gp = G;
  Gp.A(0, 1) = 3.3;
  Gp.B *= 1.1;
  const StateSpace K = state_space(test::M1(-2), Eigen::RowVector2d(1, 0.5), test::M1(2), Eigen::RowVector2d(1, 0.2));
  const StateSpace Wp = diagonal_repeat(transfer_function({0.3, 0.3}, {1, 0.01}), 2);
  const StateSpace Wu = transfer_function({0.01, 0.1}, {1, 10});
  const UncertaintyEnvelope env = relative_uncertainty(G, {Gp}, logspace(-2, 2, 60));
  const RobustPerformance r = robust_performance(G, K, env, Wp, Wu);
  for (Eigen::Index i = 0; i < r.omega.size(); ++i) {
    const cd s(0, r.omega(i));
    const Eigen::MatrixXcd g = test::tf_at(G, s), k = test::tf_at(K, s);
    const Eigen::MatrixXcd S = (Eigen::MatrixXcd::Identity(2, 2) + g * k).inverse(), T = g * k * S;
    Eigen::MatrixXcd N(5, 4);
    Eigen::MatrixXcd N22(3, 2);
    N22 << test::tf_at(Wp, s) * S, test::tf_at(Wu, s) * k * S;
    N << -env.ell(i) * T, T, -env.ell(i) * N22, N22;
    const double upper = N.jacobiSvd().singularValues()(0);
    EXPECT_NEAR(r.nominal_performance(i), N22.jacobiSvd().singularValues()(0), 1e-9);
    EXPECT_GE(r.mu_rp(i), std::max(r.mu_rs(i), r.nominal_performance(i)) * (1 - 1e-6));
    EXPECT_LE(r.mu_rp(i), upper * (1 + 1e-6));
  }
}

// The synthesis plant is the same interconnection: F_l(P, K) at jω is the N that
// robust_performance builds from G, K and ℓ = |W_o(jω)| by the S/T formulas, and its
// μ is the same. Performance on the first output only (W_p 1×2).
TEST(RobustPerformance, SynthesisPlantClosesToTheAnalysedInterconnection) {
  Eigen::MatrixXd A(3, 3);
  A << -1, 3, 0, -3, -1, 0, 0, 0, -5;
  const StateSpace G = state_space(A, Eigen::Vector3d(0, 1, 1), (Eigen::MatrixXd(2, 3) << 1, 0, 1, 0, 1, 0).finished(),
                                   (Eigen::MatrixXd(2, 1) << 0, 0.05).finished());
  const StateSpace K = state_space(test::M1(-2), Eigen::RowVector2d(1, 0.5), test::M1(2), Eigen::RowVector2d(1, 0.2));
  const StateSpace w = transfer_function({0.5, 0.2}, {0.02, 1});   // 0.2 at DC, 25 at high ω
  Eigen::MatrixXd select(1, 2);
  select << 1, 0;
  const StateSpace Wp = series(static_gain(select), transfer_function({0.3, 0.3}, {1, 0.01}));
  const StateSpace Wu = transfer_function({0.01, 0.1}, {1, 10});
  const StateSpace P = robust_performance_plant(G, w, Wp, Wu);
  ASSERT_EQ(num_inputs(P), 2 + 2 + 1);   // w_Δ, r, u (1 + 1 weighted signals: no padding)
  ASSERT_EQ(num_outputs(P), 2 + 2 + 2);  // z_Δ, W_p e, W_u u, e
  const StateSpace N = lower_lft(P, K, 2, 1);
  UncertaintyEnvelope env;
  env.omega = logspace(-2, 3, 40);
  env.ell.resize(env.omega.size());
  for (Eigen::Index i = 0; i < env.omega.size(); ++i) env.ell(i) = std::abs(test::tf_at(w, cd(0, env.omega(i)))(0, 0));
  const RobustPerformance r = robust_performance(G, K, env, Wp, Wu);
  const MuSweep sweep = mu_frequency_sweep(N, robust_performance_blocks(2, 2), env.omega);
  for (Eigen::Index i = 0; i < env.omega.size(); ++i) {
    const Eigen::MatrixXcd n = test::tf_at(N, cd(0, env.omega(i)));
    EXPECT_NEAR(sweep.mu(i), r.mu_rp(i), 1e-5 * r.mu_rp(i)) << env.omega(i);
    // The Δ_O block alone: μ_RS = σ̄(N11) = |w| σ̄(T).
    EXPECT_NEAR(n.topLeftCorner(2, 2).jacobiSvd().singularValues()(0), r.mu_rs(i), 1e-9 * (1 + r.mu_rs(i)));
  }
}

// The fitted weight covers its data at every grid point, is stable and minimum phase,
// and for data that are a rational weight's own magnitude it finds that weight.
TEST(UncertaintyWeight, CoversTheEnvelopeAndRecoversARationalWeight) {
  const StateSpace w = transfer_function({0.02, 0.2}, {0.001, 1});  // 0.2 (s/10 + 1)/(s/1000 + 1)
  UncertaintyEnvelope env;
  env.omega = logspace(-1, 5, 120);
  env.ell.resize(env.omega.size());
  for (Eigen::Index i = 0; i < env.omega.size(); ++i) env.ell(i) = std::abs(test::tf_at(w, cd(0, env.omega(i)))(0, 0));
  const UncertaintyWeight smooth = fit_uncertainty_weight(env, 1);
  EXPECT_LT(smooth.max_excess, 0.01);  // within 2.3 % of the exact weight everywhere
  EXPECT_NEAR(smooth.low_frequency, 0.2, 0.01);

  // A narrow peak (×1000 at one frequency, as a shifted resonance makes): still covered.
  env.ell(60) *= 1000;
  const UncertaintyWeight peaked = fit_uncertainty_weight(env, 4);
  const std::vector<Eigen::MatrixXcd> m = frequency_response(peaked.w, env.omega);
  for (Eigen::Index i = 0; i < env.omega.size(); ++i)
    EXPECT_GE(std::abs(m[static_cast<std::size_t>(i)](0, 0)), env.ell(i) * (1 - 1e-12)) << env.omega(i);
  EXPECT_TRUE(is_stable(peaked.w));
  EXPECT_TRUE(is_stable(state_space(peaked.w.A - peaked.w.B * peaked.w.C / peaked.w.D(0, 0), peaked.w.B,
                                    peaked.w.C, peaked.w.D)));  // zeros = poles of the inverse
}

TEST(RobustPerformance, BadInputNamesTheArgument) {
  const StateSpace G = transfer_function({1}, {1, 1});
  test::expect_invalid([&] { relative_uncertainty(G, {}, logspace(0, 1, 3)); }, "family: no members");
  test::expect_invalid([&] { relative_uncertainty(G, {static_gain(Eigen::MatrixXd::Ones(2, 1))}, logspace(0, 1, 3)); },
                       "family[0]");
  test::expect_invalid([&] { relative_uncertainty(static_gain(Eigen::MatrixXd::Ones(1, 2)), {G}, logspace(0, 1, 3)); },
                       "one input only");
  const UncertaintyEnvelope env = relative_uncertainty(G, {G}, logspace(0, 1, 3));
  test::expect_invalid([&] { robust_performance(G, static_gain(Eigen::MatrixXd::Ones(2, 1)), env, G, {}); }, "K:");
  test::expect_invalid([&] { robust_performance_plant(G, static_gain(Eigen::MatrixXd::Ones(2, 2)), G, {}); }, "Wo");
  UncertaintyEnvelope zero = env;
  zero.ell.setZero();
  test::expect_invalid([&] { fit_uncertainty_weight(zero, 1); }, "all zero");
  zero.ell(0) = std::nan("");
  test::expect_invalid([&] { fit_uncertainty_weight(zero, 1); }, "env.ell[0]");
}

}  // namespace test_robust_performance
}  // namespace flexlab
