// transfer_function (control/transfer_function.h): the realization's C(sI − A)⁻¹B + D
// against the ratio of the two polynomials evaluated directly (Horner) at complex s.
#include <gtest/gtest.h>

#include <complex>
#include <vector>

#include "control/transfer_function.h"
#include "tests/control/lti_fixtures.h"

namespace flexlab {
namespace test_transfer_function {

using cd = std::complex<double>;

cd horner(const std::vector<double>& p, cd s) {
  cd v = 0;
  for (double c : p) v = v * s + c;
  return v;
}

TEST(TransferFunction, MatchesThePolynomialRatio) {
  const std::vector<std::pair<std::vector<double>, std::vector<double>>> cases = {
      {{0.025, 0.125}, {1, 0.05}},                     // eq. 5-31: 0.025 (s+5)/(s+0.05)
      {{2, 2}, {1, 100}},                              // eq. 5-32
      {{0.04, 2e-5}, {1, 10}},                         // eq. 5-37: 0.4e-3 (100 s + 0.05)/(s + 10)
      {{0, 0, 0.15, 0.27, 0.75}, {0.01, 1.21001, 1.20121, 0.0012}},  // eq. 5-38 expanded
      {{3}, {2, 1, 5}},                                // strictly proper, a_0 ≠ 1
      {{1, -2, 1}, {4, 3, 2}},                         // biproper
      {{7}, {2}}};                                     // a static gain
  for (const auto& [num, den] : cases) {
    const StateSpace g = transfer_function(num, den);
    for (cd s : {cd(0, 0.1), cd(0, 1), cd(-0.3, 4), cd(2, -7), cd(0, 300)}) {
      const cd want = horner(num, s) / horner(den, s);
      EXPECT_NEAR(std::abs(test::tf_at(g, s)(0, 0) - want), 0, 1e-12 * (1 + std::abs(want))) << s;
    }
  }
}

TEST(TransferFunction, ThesisPerformanceWeightFromRoots) {
  // eq. 5-38's denominator (s + 0.001)(0.01 s + 1.2)(s + 1) = 0.01 (s+0.001)(s+120)(s+1).
  std::vector<double> d = poly_from_roots({-0.001, -120, -1});
  for (double& c : d) c *= 0.01;
  const std::vector<double> expanded = {0.01, 1.21001, 1.20121, 0.0012};
  ASSERT_EQ(d.size(), expanded.size());
  for (std::size_t i = 0; i < d.size(); ++i) EXPECT_NEAR(d[i], expanded[i], 1e-12);
}

TEST(TransferFunction, DiagonalRepeatIsBlockDiagonal) {
  const StateSpace w = transfer_function({1, 5}, {1, 0.05});
  const StateSpace d = diagonal_repeat(w, 3);
  EXPECT_EQ(num_states(d), 3);
  const Eigen::MatrixXcd g = test::tf_at(d, cd(0, 2));
  const cd one = test::tf_at(w, cd(0, 2))(0, 0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(std::abs(g(i, j) - (i == j ? one : 0.0)), 0, 1e-12);
}

TEST(TransferFunction, BadInputNamesTheField) {
  test::expect_invalid([] { transfer_function({1, 2, 3}, {1, 2}); }, "num: degree 2 above den's 1");
  test::expect_invalid([] { transfer_function({1}, {0, 0}); }, "den: all coefficients are zero");
  test::expect_invalid([] { transfer_function({}, {1}); }, "num: no coefficients");
  test::expect_invalid([] { transfer_function({1}, {1, std::nan("")}); }, "den[1] is not finite");
  test::expect_invalid([] { diagonal_repeat(transfer_function({1}, {1, 1}), 0); }, "n: must be");
}

}  // namespace test_transfer_function
}  // namespace flexlab
