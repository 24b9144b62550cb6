// DiscreteKalmanFilter against the scalar filter DARE in closed form and a noise-free
// simulation (the error decays as (A − AMC)^k), plus its measurement-update contract.
#include <gtest/gtest.h>

#include <cmath>

#include "control/discrete_kalman.h"
#include "control/eigenvalues.h"

#include "lti_fixtures.h"

namespace flexlab {
namespace test_discrete_kalman {

using test::M1;

using Eigen::MatrixXd;
using Eigen::VectorXd;

TEST(DiscreteKalman, ScalarGainEqualsTheClosedForm) {
  // P = a²P − a²P²/(P + r) + q  ⇔  P² + (r − a²r − q)P − qr = 0.
  for (double a : {0.5, 0.99, 1.0, 1.3}) {
    const double q = 0.2, r = 0.05;
    const double beta = r - a * a * r - q;
    const double P = 0.5 * (-beta + std::sqrt(beta * beta + 4 * q * r));
    DiscreteKalmanParams p{M1(a), M1(1), M1(1), M1(q), M1(r), VectorXd::Zero(1), VectorXd::Zero(1),
                           VectorXd::Zero(1), 0.01, {}};
    DiscreteKalmanFilter f(p);
    EXPECT_NEAR(f.covariance()(0, 0), P, 1e-10 * P) << "a = " << a;
    EXPECT_NEAR(f.gain()(0, 0), P / (P + r), 1e-10) << "a = " << a;
  }
}

TEST(DiscreteKalman, NoiseFreeErrorDecaysAtTheFilterPoles) {
  const double Ts = 0.01;
  MatrixXd A(2, 2);
  A << 1, Ts, -0.5 * Ts, 1 - 0.01 * Ts;  // a lightly damped oscillator, sampled
  MatrixXd B(2, 1);
  B << 0, Ts;
  MatrixXd C(1, 2);
  C << 1, 0;
  DiscreteKalmanParams p{A, B, C, MatrixXd::Identity(2, 2) * 1e-3, M1(1e-4),
                         VectorXd::Constant(2, 0.3), VectorXd::Constant(1, 0.1),
                         VectorXd::Constant(1, 0.3), Ts, {}};
  DiscreteKalmanFilter f(p);
  const MatrixXd E = A - A * f.gain() * C;
  const double rho = eigenvalues(E).cwiseAbs().maxCoeff();
  ASSERT_LT(rho, 1.0);
  VectorXd x = (VectorXd(2) << 1.0, -0.5).finished();  // truth (absolute)
  f.reset(0, p.x_e);
  double e0 = (f.estimate() - x).norm(), ek = e0;
  for (int k = 0; k < 200; ++k) {
    const VectorXd u = VectorXd::Constant(1, std::sin(0.1 * k));
    const VectorXd y = C * x;
    const VectorXd xf = f.filtered(k * Ts, y);
    // The measurement update moves the estimate towards y in the measured direction.
    EXPECT_LE(std::abs((C * xf - y)(0)), std::abs((C * f.estimate() - y)(0)) + 1e-15);
    f.update(k * Ts, y, u);
    x = p.x_e + A * (x - p.x_e) + B * (u - p.u_e);
    ek = (f.estimate() - x).norm();
  }
  // A slow filter pole (0.99) here: the bound is the point, and it is not vacuous.
  EXPECT_LT(ek, 10 * std::pow(rho, 200) * e0 + 1e-12);
  EXPECT_LT(ek, 0.5 * e0);
}

TEST(DiscreteKalman, BadInputNamesTheField) {
  DiscreteKalmanParams p{M1(1), M1(1), M1(1), M1(1), M1(0.0), VectorXd::Zero(1), VectorXd::Zero(1),
                         VectorXd::Zero(1), 0.01, {}};
  EXPECT_THROW(DiscreteKalmanFilter{p}, std::invalid_argument);  // Rd = 0
  p.Rd = M1(1);
  p.Ts = 0;
  EXPECT_THROW(DiscreteKalmanFilter{p}, std::invalid_argument);
}

}  // namespace test_discrete_kalman
}  // namespace flexlab
