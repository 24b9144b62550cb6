// mixed_sensitivity_plant (control/robust/mixed_sensitivity.h): closing P with any K
// gives [Ws S; WT T; Wu K S] — checked against S = (I + GK)⁻¹, T = GKS formed from
// G, K and the weights evaluated separately (tests/control/lti_fixtures.h tf_at).
#include <gtest/gtest.h>

#include <complex>
#include <random>

#include "control/interconnect.h"
#include "control/robust/mixed_sensitivity.h"
#include "control/transfer_function.h"
#include "tests/control/lti_fixtures.h"

namespace flexlab {
namespace test_mixed_sensitivity {

using cd = std::complex<double>;
using test::tf_at;

StateSpace random_system(int n, int m, int p, unsigned seed, double d_scale) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return d(gen); });
  A -= (A.eigenvalues().real().maxCoeff() + 0.5) * Eigen::MatrixXd::Identity(n, n);
  return state_space(A, Eigen::MatrixXd::NullaryExpr(n, m, [&] { return d(gen); }),
                     Eigen::MatrixXd::NullaryExpr(p, n, [&] { return d(gen); }),
                     d_scale * Eigen::MatrixXd::NullaryExpr(p, m, [&] { return d(gen); }));
}

TEST(MixedSensitivity, ClosedGeneralizedPlantIsWeightedSTAndKS) {
  // G: 2 outputs, 1 input (as the L-shape), with a feedthrough to exercise D_G terms.
  const StateSpace G = random_system(4, 1, 2, 11, 0.3);
  MixedSensitivityWeights w;
  w.Ws = diagonal_repeat(transfer_function({0.025, 0.125}, {1, 0.05}), 2);
  w.WT = append(transfer_function({2, 2}, {1, 100}), transfer_function({1, 3}, {1, 30}));
  w.Wu = transfer_function({1e-3, 1e-4}, {1, 1});
  const StateSpace P = mixed_sensitivity_plant(G, w);
  EXPECT_EQ(num_inputs(P), 3);
  EXPECT_EQ(num_outputs(P), 2 + 2 + 1 + 2);
  const StateSpace K = random_system(3, 2, 1, 12, 0.5);
  const StateSpace cl = lower_lft(P, K, 2, 1);
  for (cd s : {cd(0, 0.1), cd(0, 2), cd(-0.2, 9), cd(0, 150)}) {
    const Eigen::MatrixXcd g = tf_at(G, s), k = tf_at(K, s);
    const Eigen::MatrixXcd S = (Eigen::MatrixXcd::Identity(2, 2) + g * k).inverse();
    const Eigen::MatrixXcd T = g * k * S;
    Eigen::MatrixXcd want(5, 2);
    want << tf_at(w.Ws, s) * S, tf_at(w.WT, s) * T, tf_at(w.Wu, s) * k * S;
    EXPECT_LT((tf_at(cl, s) - want).norm(), 1e-10 * want.norm()) << s;
  }
}

TEST(MixedSensitivity, BadWeightsNameTheWeight) {
  const StateSpace G = random_system(2, 1, 2, 3, 0);
  MixedSensitivityWeights w;
  w.Ws = static_gain(Eigen::MatrixXd::Identity(2, 2));
  w.WT = static_gain(Eigen::MatrixXd::Identity(2, 2));
  w.Wu = static_gain(Eigen::MatrixXd::Identity(2, 2));
  test::expect_invalid([&] { mixed_sensitivity_plant(G, w); }, "Wu is 2x2, expected 1x1");
  w.Wu = static_gain(test::M1(1));
  w.WT = static_gain(test::M1(1));
  test::expect_invalid([&] { mixed_sensitivity_plant(G, w); }, "WT is 1x1, expected 2x2");
  w.WT = static_gain(Eigen::MatrixXd::Identity(2, 2), 0.01);
  test::expect_invalid([&] { mixed_sensitivity_plant(G, w); }, "WT: must be continuous");
}

}  // namespace test_mixed_sensitivity
}  // namespace flexlab
