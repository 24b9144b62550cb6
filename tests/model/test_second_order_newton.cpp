// CvodeIntegrator's second-order mode (x = [v; p], p' = v: half-size Newton
// systems, second_order_linear_solver.h) on a stiff, lightly damped linear
// mechanical system against the matrix exponential and against CVODE's own
// dense solver; its difference-quotient Jacobian; the tolerance map and the
// Jacobian-validity hook.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <unsupported/Eigen/MatrixFunctions>

#include "model/ode_cvode.h"

namespace flexlab {
namespace test_second_order_newton {

// M p'' + C p' + K p = 0 with modes near 1, 30 and 1e4 rad/s (ζ ≈ 1e-3 … 0.1),
// written as x = [v; p]: v' = A_v v + A_p p, p' = v.
struct Mech3 {
  Eigen::MatrixXd Av, Ap, A;  // A: the full 6 × 6 system matrix
  Mech3() {
    Eigen::Matrix3d K = Eigen::Vector3d(1.0, 900.0, 1e8).asDiagonal();
    Eigen::Matrix3d T;
    T << 1.0, 0.3, -0.2, 0.1, 1.0, 0.4, -0.3, 0.2, 1.0;  // couples the modes
    const Eigen::Matrix3d Minv = (T * T.transpose()).inverse();
    const Eigen::Matrix3d Kp = T * K * T.transpose();
    const Eigen::Matrix3d Cp = 2e-3 * (T * T.transpose()) + 2e-5 * Kp;
    Ap = -Minv * Kp;
    Av = -Minv * Cp;
    A = Eigen::MatrixXd::Zero(6, 6);
    A.topLeftCorner(3, 3) = Av;
    A.topRightCorner(3, 3) = Ap;
    A.bottomLeftCorner(3, 3).setIdentity();
  }
  OdeRhs rhs() const {
    return [A = A](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) {
      xd.noalias() = A * x;
    };
  }
  OdeJacobian jac() const {
    return [A = A](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd> J) { J = A; };
  }
};

Eigen::VectorXd x0() {
  Eigen::VectorXd x(6);
  x << 0.05, -0.1, 0.02, 1e-2, 2e-2, -1e-2;
  return x;
}

OdeOptions options(bool second_order) {
  OdeOptions o;
  o.rtol = 1e-7;
  o.atol = 1e-10;
  o.max_order = 2;
  o.second_order = second_order;
  return o;
}

// Runs to 1 s in 1 ms pieces; returns max |x − exact| over the pieces relative
// to the largest |exact| (the stiff mode's transient, ~10, in the first ms).
double run(CvodeIntegrator& ode, const Eigen::MatrixXd& A) {
  ode.reset(0.0, x0());
  double worst = 0, size = 0;
  for (int k = 1; k <= 1000; ++k) {
    ode.advance_to(1e-3 * k);
    const Eigen::VectorXd exact = (A * (1e-3 * k)).exp() * x0();
    worst = std::max(worst, (ode.state() - exact).lpNorm<Eigen::Infinity>());
    size = std::max(size, exact.lpNorm<Eigen::Infinity>());
  }
  return worst / size;
}

TEST(SecondOrderNewton, MatchesMatrixExponentialLikeTheDenseSolver) {
  const Mech3 m;
  CvodeIntegrator half(6, m.rhs(), options(true), m.jac());
  CvodeIntegrator dense(6, m.rhs(), options(false), m.jac());
  const double e_half = run(half, m.A);
  const double e_dense = run(dense, m.A);
  // Measured: 1.1e-4 for both (the stiff transient in the first ms).
  std::printf("second-order Newton: max relative error %.3e (dense solver %.3e), %ld steps\n", e_half, e_dense,
              half.stats().steps);
  EXPECT_LT(e_half, 3e-4);
  EXPECT_LT(e_dense, 3e-4);
  EXPECT_LT(std::abs(e_half - e_dense), 0.1 * e_dense);
  EXPECT_GT(half.stats().linear_setups, 0);
  EXPECT_GE(half.stats().newton_iters, half.stats().steps);
}

TEST(SecondOrderNewton, DifferenceQuotientJacobianOfTheVelocityRowsOnly) {
  const Mech3 m;
  CvodeIntegrator dq(6, m.rhs(), options(true));
  CvodeIntegrator exact(6, m.rhs(), options(true), m.jac());
  EXPECT_LT(run(dq, m.A), 3e-4);
  run(exact, m.A);
  // Each Jacobian costs one RHS per state (6), the analytic one none.
  const OdeStats a = dq.stats(), b = exact.stats();
  EXPECT_GT(a.jac_evals, 0);
  EXPECT_GE(a.rhs_evals - b.rhs_evals, 6 * a.jac_evals - 6 * 5);
}

TEST(SecondOrderNewton, ToleranceMapAppliesTheTolerancesToTheMappedState) {
  // z = x − d(t) with a known d: integrating z and mapping back must give x,
  // and with the map the error weights are those of x.
  const Mech3 m;
  const Eigen::VectorXd d0 = (Eigen::VectorXd(6) << 0, 0, 0, 50.0, -20.0, 10.0).finished();
  OdeRhs rhs = [&](double, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> zd) {
    zd.noalias() = m.A * (z + d0);  // x = z + d0, d0 constant: z' = x'
  };
  OdeJacobian jac = [&](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd> J) { J = m.A; };
  OdeToleranceMap map = [&](double, const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::Ref<Eigen::VectorXd> y) {
    y = z + d0;
  };
  CvodeIntegrator mapped(6, rhs, options(true), jac, map);
  CvodeIntegrator plain(6, m.rhs(), options(true), m.jac());
  mapped.reset(0.0, x0() - d0);
  plain.reset(0.0, x0());
  for (int k = 1; k <= 200; ++k) {
    mapped.advance_to(1e-3 * k);
    plain.advance_to(1e-3 * k);
  }
  // The same weights: about the same steps and answer (rounding in z = x − d0
  // makes the step sequences part a little).
  const double ratio = static_cast<double>(mapped.stats().steps) / static_cast<double>(plain.stats().steps);
  EXPECT_NEAR(ratio, 1.0, 0.05);
  EXPECT_LT((mapped.state() + d0 - plain.state()).lpNorm<Eigen::Infinity>(), 1e-5 * x0().lpNorm<Eigen::Infinity>());
}

TEST(SecondOrderNewton, JacobianValidityHookForcesFreshJacobians) {
  const Mech3 m;
  int asked = 0;
  OdeJacobianValid never = [&](const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&) {
    ++asked;
    return false;
  };
  CvodeIntegrator fresh(6, m.rhs(), options(true), m.jac(), {}, never);
  CvodeIntegrator normal(6, m.rhs(), options(true), m.jac());
  EXPECT_LT(run(fresh, m.A), 3e-4);
  run(normal, m.A);
  EXPECT_GT(asked, 0);
  EXPECT_EQ(fresh.stats().jac_evals, fresh.stats().linear_setups);  // one per setup
  EXPECT_LT(normal.stats().jac_evals, fresh.stats().jac_evals);
}

TEST(SecondOrderNewton, RejectsAnOddSize) {
  OdeOptions o;
  o.second_order = true;
  auto f = [](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xd) { xd = -x; };
  EXPECT_THROW(CvodeIntegrator(3, f, o), std::invalid_argument);
}

}  // namespace test_second_order_newton
}  // namespace flexlab
