// The analytic linearization (eqs. 2-28…2-33) against a central-difference
// Jacobian of the nonlinear right-hand side at the equilibrium, for the
// L-shape and the two-joint mechanism at several configurations.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "model/erls_dynamics.h"
#include "model/linearize.h"
#include "test_support.h"

using namespace flexlab;

namespace test_linearize {

struct JacobianCheck {
  double max_rel_error = 0;
  int compared = 0;
  std::string worst;  // where the largest error is
};

// Compares F and G with central differences of ẋ = f(x, v). Entries whose
// magnitude is below `floor` × (largest entry of their column) are skipped.
JacobianCheck compare_with_central_differences(const Mechanism& m, const LinearModel& lm,
                                               double floor) {
  const int ns = static_cast<int>(lm.F.rows());
  const int nq = m.num_joints();
  ErlsWorkspace ws(m);
  const Eigen::VectorXd xe = lm.equilibrium.x;
  auto f = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& v) {
    ErlsInput in{v.head(nq), {}};
    if (m.tip_node >= 0) in.loads.push_back({m.tip_node + 1, v.tail(3), Eigen::Vector3d::Zero()});
    Eigen::VectorXd xd(ns);
    erls_state_derivative(m, x, in, ws, xd);
    return xd;
  };
  const Eigen::VectorXd ve = lm.input_e;
  // The equilibrium really is one.
  EXPECT_LT(f(xe, ve).head(ns / 2).cwiseAbs().maxCoeff(), 1e-6);

  JacobianCheck out;
  auto check_column = [&](const Eigen::VectorXd& numeric, const Eigen::VectorXd& analytic,
                          const std::string& col) {
    const double scale = std::max(numeric.cwiseAbs().maxCoeff(), analytic.cwiseAbs().maxCoeff());
    if (scale == 0) return;
    for (int i = 0; i < numeric.size(); ++i) {
      const double a = analytic[i], b = numeric[i];
      if (std::max(std::abs(a), std::abs(b)) < floor * scale) continue;
      const double rel = std::abs(a - b) / std::max(std::abs(a), std::abs(b));
      if (rel > out.max_rel_error) {
        out.max_rel_error = rel;
        out.worst = "row " + lm.state_labels[i] + ", column " + col + ": analytic " +
                    std::to_string(a) + ", numeric " + std::to_string(b) + ", column scale " +
                    std::to_string(scale);
      }
      ++out.compared;
    }
  };
  for (int j = 0; j < ns; ++j) {
    // Velocities enter at most quadratically, so a central difference is exact
    // for any step there: a large one keeps round-off out. u and q: small steps.
    const bool is_velocity = j < ns / 2;
    const bool is_u = !is_velocity && (j < ns / 2 + m.num_free());
    const double h = is_velocity ? 1e-2 : is_u ? 1e-7 : 1e-5;
    Eigen::VectorXd xp = xe, xm = xe;
    xp[j] += h;
    xm[j] -= h;
    check_column((f(xp, ve) - f(xm, ve)) / (2 * h), lm.F.col(j), lm.state_labels[j]);
  }
  for (int j = 0; j < lm.G.cols(); ++j) {
    const double h = 1e-3;
    Eigen::VectorXd vp = ve, vm = ve;
    vp[j] += h;
    vm[j] -= h;
    check_column((f(xe, vp) - f(xe, vm)) / (2 * h), lm.G.col(j), lm.input_labels[j]);
  }
  return out;
}

double deg(double d) { return d * std::numbers::pi / 180.0; }

class LShapeLinearization : public ::testing::TestWithParam<double> {};

TEST_P(LShapeLinearization, MatchesCentralDifferenceJacobian) {
  const Mechanism m = test::load("lshape");
  const LinearModel lm = linearize(m, Eigen::VectorXd::Constant(1, deg(GetParam())));
  ASSERT_EQ(lm.F.rows(), 50);
  const JacobianCheck c = compare_with_central_differences(m, lm, 1e-7);
  EXPECT_GT(c.compared, 500);
  EXPECT_LT(c.max_rel_error, 1e-5) << "q = " << GetParam() << " deg; " << c.worst;
}

INSTANTIATE_TEST_SUITE_P(Angles, LShapeLinearization, ::testing::Values(0.0, 45.0, 90.0));

class TwoLinkLinearization
    : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(TwoLinkLinearization, MatchesCentralDifferenceJacobian) {
  const Mechanism m = test::load("two_link");
  ASSERT_EQ(m.num_joints(), 2);
  Eigen::VectorXd q(2);
  q << deg(GetParam().first), deg(GetParam().second);
  const LinearModel lm = linearize(m, q);
  const JacobianCheck c = compare_with_central_differences(m, lm, 1e-7);
  EXPECT_GT(c.compared, 500);
  EXPECT_LT(c.max_rel_error, 1e-5) << c.worst;
}

INSTANTIATE_TEST_SUITE_P(Angles, TwoLinkLinearization,
                         ::testing::Values(std::make_pair(0.0, 0.0), std::make_pair(45.0, 30.0),
                                           std::make_pair(90.0, -60.0)));

TEST(Linearization, GravityTorqueAndRigidModeAtVertical) {
  // At q = 90° the arm is inverted: zero holding torque, one unstable real pole.
  const Mechanism m = test::load("lshape");
  const LinearModel lm = linearize(m, Eigen::VectorXd::Constant(1, deg(90)), {"q", "u19"});
  EXPECT_NEAR(lm.equilibrium.torque[0], 0.0, 1e-9);
  Eigen::EigenSolver<Eigen::MatrixXd> es(lm.F, false);
  int unstable = 0;
  for (int i = 0; i < 50; ++i) unstable += es.eigenvalues()[i].real() > 1e-6;
  EXPECT_EQ(unstable, 1);
  // At q = 0 the holding torque is the gravity moment of the two links:
  // g (m1 L1/2 + m2 L1) with m = ρ a b L (link 2's centroid is at radius L1).
  const LinearModel l0 = linearize(m, Eigen::VectorXd::Zero(1));
  const double mlink = 7850 * 0.03 * 0.01 * 0.5;
  EXPECT_NEAR(l0.equilibrium.torque[0], 9.81 * (mlink * 0.25 + mlink * 0.5), 1e-3);
}

}  // namespace test_linearize
