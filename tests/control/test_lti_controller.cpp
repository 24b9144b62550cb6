// LtiController (control/lti_controller.h): its commands equal the discrete system
// simulated on the same error sequence (control/time_response.h simulate), offset by
// u0, and saturation clips the output only.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "control/lti_controller.h"
#include "control/time_response.h"
#include "tests/control/lti_fixtures.h"

namespace flexlab {
namespace test_lti_controller {

StateSpace random_discrete(int n, int ni, int no, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return d(gen); });
  A *= 0.9 / A.eigenvalues().cwiseAbs().maxCoeff();
  return state_space(A, Eigen::MatrixXd::NullaryExpr(n, ni, [&] { return d(gen); }),
                     Eigen::MatrixXd::NullaryExpr(no, n, [&] { return d(gen); }),
                     Eigen::MatrixXd::NullaryExpr(no, ni, [&] { return d(gen); }), 0.001);
}

TEST(LtiController, CommandsAreTheSimulatedSystemOnTheErrors) {
  LtiControllerConfig c;
  c.K = random_discrete(4, 2, 1, 3);
  c.measurement = {2, 0};  // e0 = r[0] − y[2], e1 = 0.5 + 0.25 r[0] − y[0]
  c.reference_map = Eigen::Vector2d(1, 0.25);
  c.setpoint = Eigen::Vector2d(0, 0.5);
  c.input_labels = {"q", "u25"};
  c.u0 = Eigen::VectorXd::Constant(1, 7.0);
  LtiController k(c);
  k.reset(0);
  std::mt19937 gen(5);
  std::normal_distribution<double> d;
  const int N = 50;
  Eigen::MatrixXd e(2, N);
  Eigen::VectorXd got(N);
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector3d y(d(gen), d(gen), d(gen));
    const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, d(gen));
    e.col(i) << r(0) - y(2), 0.5 + 0.25 * r(0) - y(0);
    got(i) = k.update(i * 0.001, y, r)(0);
    EXPECT_EQ(k.signals(), e.col(i));
  }
  const Eigen::MatrixXd want = simulate(c.K, e, Eigen::VectorXd());
  for (int i = 0; i < N; ++i) EXPECT_NEAR(got(i), 7.0 + want(0, i), 1e-12) << i;
  EXPECT_EQ(k.signal_labels(), (std::vector<std::string>{"e.q", "e.u25"}));
}

TEST(LtiController, SaturatesTheOutputOnly) {
  LtiControllerConfig c;
  c.K = state_space(test::M1(1.0), test::M1(1.0), test::M1(1.0), test::M1(0.0), 0.01);  // a summer
  c.measurement = {0};
  c.reference_map = test::M1(1.0);
  c.u0 = Eigen::VectorXd::Constant(1, 0.0);
  c.u_min = Eigen::VectorXd::Constant(1, -2.0);
  c.u_max = Eigen::VectorXd::Constant(1, 2.0);
  LtiController k(c);
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(1), r = Eigen::VectorXd::Ones(1);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(k.update(0, y, r)(0), std::min(2.0, double(i)));
  k.reset(0);
  EXPECT_EQ(k.update(0, y, r)(0), 0.0);
}

TEST(LtiController, BadConfigNamesTheField) {
  LtiControllerConfig c;
  c.K = state_space(test::M1(0.5), test::M1(1.0), test::M1(1.0), test::M1(0.0));
  c.measurement = {0};
  c.reference_map = test::M1(1.0);
  c.u0 = Eigen::VectorXd::Zero(1);
  test::expect_invalid([&] { LtiController{c}; }, "K: must be discrete");
  c.K.Ts = 0.001;
  c.measurement = {0, 1};
  test::expect_invalid([&] { LtiController{c}; }, "measurement has 2 entries");
  c.measurement = {0};
  c.u0 = Eigen::VectorXd::Constant(1, NAN);
  test::expect_invalid([&] { LtiController{c}; }, "u0[0] is not finite");
  c.u0 = Eigen::VectorXd::Zero(1);
  LtiController k(c);
  test::expect_invalid([&] { k.update(0, Eigen::VectorXd(), Eigen::VectorXd::Zero(1)); }, "beyond the rig's 0");
  test::expect_invalid([&] { k.update(0, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(2)); }, "the reference has 2");
}

}  // namespace test_lti_controller
}  // namespace flexlab
