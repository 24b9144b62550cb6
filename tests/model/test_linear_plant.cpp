// LinearPlant (model/linear_plant.h): exact zero-order-hold stepping, and that a long
// run at a fixed period computes Φ and Γ once — the times t_k = k·Ts carry rounding
// that grows with t, and a tolerance relative to h alone re-did the matrix
// exponential nearly every period after ~10 s (a 40 s linear run took 17 s of wall time).
#include <gtest/gtest.h>

#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "model/linear_plant.h"
#include "model/linearize.h"
#include "test_support.h"

using namespace flexlab;

TEST(LinearPlant, ALongRunAtOnePeriodDiscretizesOnceAndStaysExact) {
  const Mechanism m = test::load("lshape");
  const LinearModel lm = linearize(m, Eigen::VectorXd::Constant(1, 0.0));  // horizontal: stable, slowly decaying
  LinearPlant plant(lm, m.tip_node + 1);
  Eigen::VectorXd x0 = lm.equilibrium.x;
  x0[m.num_free()] += 0.01;  // a push on q̇ (state layout [u̇, q̇, u, q])
  plant.reset(0.0, x0);
  plant.set_input(lm.equilibrium.torque, {});
  const double Ts = 1e-3;
  const long n = 100000;  // 100 s, t_k as the Loop computes it: t0 + k·Ts
  for (long k = 1; k <= n; ++k) plant.advance_to(static_cast<double>(k) * Ts);
  EXPECT_EQ(plant.discretizations(), 1);
  // Against the exact solution at t = 100 s (the equilibrium input is held: Δv = 0),
  // exp(F·Ts)^n from F alone (the plant exponentiates [F G; 0 0]; one exponential of
  // F·100 s would lose digits to its squarings: its modes reach 1e4 rad/s).
  const Eigen::MatrixXd step = (lm.F * Ts).exp();
  Eigen::VectorXd exact = x0 - lm.equilibrium.x;
  for (long k = 0; k < n; ++k) exact = step * exact;
  const Eigen::VectorXd got = plant.state() - lm.equilibrium.x;
  EXPECT_LT((got - exact).norm(), 1e-9 * std::max(1.0, exact.norm())) << (got - exact).norm();
  // Another period is another discretization.
  plant.advance_to(plant.time() + 2 * Ts);
  EXPECT_EQ(plant.discretizations(), 2);
}
