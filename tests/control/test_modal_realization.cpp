// modal_realization against systems whose modes are known by construction: a scrambled
// block-diagonal system with one unreachable and one unseen mode, and a stiff
// structure (0.1 … 1e5 rad/s, ζ 1e-5, physical coordinates) with one mode the input
// cannot reach. Oracles: the kept poles are the constructed ones, the reduced transfer
// function equals the full one (dense complex LU, tf_at), T_inv T = I.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "control/modal_realization.h"

#include "lti_fixtures.h"

namespace flexlab {
namespace test_modal_realization {

using Eigen::MatrixXd;
using cd = std::complex<double>;
using test::expect_invalid;
using test::tf_at;

double worst_tf_gap(const StateSpace& full, const StateSpace& reduced, double w_lo, double w_hi) {
  double worst = 0;
  for (int i = 0; i <= 60; ++i) {
    const cd s(0.0, w_lo * std::pow(w_hi / w_lo, i / 60.0));
    const Eigen::MatrixXcd g = tf_at(full, s), gr = tf_at(reduced, s);
    worst = std::max(worst, (g - gr).norm() / g.norm());
  }
  return worst;
}

TEST(ModalRealization, KeepsExactlyTheModesTheInputReachesAndTheOutputSees) {
  // Modal form: λ = −1, 2 (real), −0.1 ± 5j (kept), −0.2 ± 7j (B = 0: unreachable),
  // −0.3 ± 11j (C = 0: unseen); two inputs, two outputs; then x = S z, S random.
  MatrixXd Am = MatrixXd::Zero(8, 8);
  Am(0, 0) = -1;
  Am(1, 1) = 2;
  Am.block(2, 2, 2, 2) << -0.1, 5, -5, -0.1;
  Am.block(4, 4, 2, 2) << -0.2, 7, -7, -0.2;
  Am.block(6, 6, 2, 2) << -0.3, 11, -11, -0.3;
  std::mt19937 rng(7);
  MatrixXd Bm = test::randn(8, 2, rng), Cm = test::randn(2, 8, rng);
  Bm.middleRows(4, 2).setZero();
  Cm.middleCols(6, 2).setZero();
  const MatrixXd S = MatrixXd::Identity(8, 8) + 0.3 * test::randn(8, 8, rng);
  const MatrixXd Si = S.inverse();
  const StateSpace full{S * Am * Si, S * Bm, Cm * Si, MatrixXd::Zero(2, 2), 0.0};
  const ModalRealization m = modal_realization(full);
  ASSERT_EQ(m.sys.A.rows(), 4);
  EXPECT_EQ(m.dropped, 2);
  ASSERT_EQ(m.poles.size(), 3u);  // sorted by |λ|
  EXPECT_NEAR(std::abs(m.poles[0] - cd(-1, 0)), 0, 1e-12);
  EXPECT_NEAR(std::abs(m.poles[1] - cd(2, 0)), 0, 1e-12);
  EXPECT_NEAR(std::abs(m.poles[2] - cd(-0.1, 5)), 0, 1e-12);
  // The block form, and x = T z, z = T_inv x on the kept modes.
  EXPECT_NEAR(m.sys.A(2, 3), 5, 1e-12);
  EXPECT_NEAR(m.sys.A(3, 2), -5, 1e-12);
  EXPECT_LT((m.T_inv * m.T - MatrixXd::Identity(4, 4)).norm(), 1e-12);
  EXPECT_LT((m.T_inv * full.A * m.T - m.sys.A).norm(), 1e-11 * full.A.norm());
  // Each mode's rows of B_r have unit norm.
  EXPECT_NEAR(m.sys.B.row(0).norm(), 1, 1e-12);
  EXPECT_NEAR(m.sys.B.row(1).norm(), 1, 1e-12);
  EXPECT_NEAR(m.sys.B.middleRows(2, 2).norm(), 1, 1e-12);
  // Dropping what the input cannot reach or the output cannot see changes nothing.
  EXPECT_LT(worst_tf_gap(full, m.sys, 0.1, 100), 1e-10);
}

TEST(ModalRealization, AStiffStructureInPhysicalCoordinatesLosesOnlyTheUnreachableMode) {
  test::StiffStructure st = test::stiff_structure(12, 1.0, 1e4, 1e-4, 3);
  // The input must not reach mode 5 (its modal participation Φ₅ᵀ b = 0).
  const Eigen::Index k = st.omega.size();
  Eigen::VectorXd b = st.Phi.transpose() * st.B.bottomRows(k);
  b(5) = 0;
  st.B.bottomRows(k) = st.Phi * b;
  const StateSpace full{st.A, st.B, st.H, MatrixXd::Zero(2, 1), 0.0};
  const ModalRealization m = modal_realization(full);
  EXPECT_EQ(m.dropped, 1);
  ASSERT_EQ(m.sys.A.rows(), 2 * (k - 1));
  for (std::size_t i = 0; i < m.poles.size(); ++i) {
    const Eigen::Index mode = static_cast<Eigen::Index>(i < 5 ? i : i + 1);
    EXPECT_NEAR(std::abs(m.poles[i]), st.omega(mode), 1e-8 * st.omega(mode)) << i;
  }
  EXPECT_LT(worst_tf_gap(full, m.sys, 0.5, 2e4), 1e-7);
}

TEST(ModalRealization, RefusesWhatHasNoModalForm) {
  MatrixXd A(2, 2);
  A << 0, 1, 0, 0;  // a free rigid coordinate: a Jordan block at 0
  const StateSpace rigid{A, MatrixXd::Identity(2, 1), MatrixXd::Identity(1, 2), MatrixXd::Zero(1, 1), 0.0};
  expect_invalid([&] { modal_realization(rigid); }, "dependent");
  StateSpace disc = rigid;
  disc.A = MatrixXd::Identity(2, 2) * 0.5;
  disc.Ts = 0.01;
  expect_invalid([&] { modal_realization(disc); }, "discrete");
  disc.Ts = 0;
  expect_invalid([&] { modal_realization(disc, 0.0); }, "tol");
  expect_invalid([&] { modal_realization(disc, 1.5); }, "tol");
}

}  // namespace test_modal_realization
}  // namespace flexlab
