// OpenLoopController: a constant torque, checked on construction and change.
#include "control/open_loop.h"

#include <gtest/gtest.h>

#include <cmath>

namespace flexlab {
namespace test_open_loop {

TEST(OpenLoopController, ReturnsItsConstantTorque) {
  OpenLoopController zero(2);
  EXPECT_EQ(zero.num_actuators(), 2);
  EXPECT_EQ(zero.update(0.0, Eigen::VectorXd::Ones(3), {}), Eigen::Vector2d::Zero());
  OpenLoopController hold(Eigen::VectorXd::Constant(1, 1.25));  // e.g. τ_e
  hold.reset(0.0);
  EXPECT_EQ(hold.update(5.0, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1))[0], 1.25);
  hold.set_torque(Eigen::VectorXd::Constant(1, -0.5));
  EXPECT_EQ(hold.update(6.0, {}, {})[0], -0.5);
  EXPECT_EQ(hold.name(), "open_loop");
}

TEST(OpenLoopController, RejectsBadTorques) {
  EXPECT_THROW(OpenLoopController(0), std::invalid_argument);
  EXPECT_THROW(OpenLoopController(Eigen::VectorXd()), std::invalid_argument);
  EXPECT_THROW(OpenLoopController(Eigen::VectorXd::Constant(1, std::nan(""))), std::invalid_argument);
  OpenLoopController c(1);
  EXPECT_THROW(c.set_torque(Eigen::Vector2d::Zero()), std::invalid_argument);
  EXPECT_THROW(c.set_torque(Eigen::VectorXd::Constant(1, INFINITY)), std::invalid_argument);
}

}  // namespace test_open_loop
}  // namespace flexlab
