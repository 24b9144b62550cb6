// The nonlinear ERLS dynamics against physics it must reproduce: the rigid
// pendulum when the links are nearly rigid, conservation of mechanical energy
// without damping and gravity, and the kinetic energy of a rigid rotation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "model/energy.h"
#include "model/equilibrium.h"
#include "model/erls_plant.h"
#include "model/linearize.h"
#include "model/modes.h"
#include "test_support.h"

using namespace flexlab;

namespace test_erls_dynamics {

const double rho = 7850, a = 0.03, b = 0.01, L1 = 0.5, L2 = 0.5, g = 9.81;
const double m1 = rho * a * b * L1, m2 = rho * a * b * L2;
// By hand: inertia about the motor axis and gravity moment of the L-shape.
const double J_hub = m1 * (L1 * L1 / 3 + a * a / 12) + m2 * (L1 * L1 + (a * a + b * b) / 12);
const double gravity_moment = g * (m1 * L1 / 2 + m2 * L1);  // × cos q

// Rigid pendulum J q̈ = τ − G cos q, integrated by classical RK4.
double rigid_pendulum(double q0, double tau, double T) {
  double q = q0, w = 0;
  const int steps = 100000;
  const double h = T / steps;
  auto acc = [&](double qq) { return (tau - gravity_moment * std::cos(qq)) / J_hub; };
  for (int i = 0; i < steps; ++i) {
    const double k1q = w, k1w = acc(q);
    const double k2q = w + 0.5 * h * k1w, k2w = acc(q + 0.5 * h * k1q);
    const double k3q = w + 0.5 * h * k2w, k3w = acc(q + 0.5 * h * k2q);
    const double k4q = w + h * k3w, k4w = acc(q + h * k3q);
    q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    w += h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
  }
  return q;
}

TEST(ErlsDynamics, KineticEnergyOfRigidRotationIsHalfJOmegaSquared) {
  const Mechanism m = test::load("lshape");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(50);
  x[24] = 2.0;  // q̇ [rad/s]
  x[49] = 0.3;  // q
  const MechanicalEnergy E = mechanical_energy(m, x);
  EXPECT_NEAR(E.kinetic, 0.5 * J_hub * 4.0, 1e-12 * J_hub);
  EXPECT_NEAR(E.elastic, 0.0, 1e-15);
  // Potential: −g·(−y_c) m: centroids at radius L1/2 and L1, height r sin q.
  EXPECT_NEAR(E.gravity, g * (m1 * L1 / 2 + m2 * L1) * std::sin(0.3), 1e-12);
}

TEST(ErlsDynamics, StiffLimitFollowsRigidPendulum) {
  MechanismOverrides o;
  o.E_scale = 1e6;
  const Mechanism m = test::load("lshape", o);
  ErlsPlant plant(m, {1e-9, 1e-12, 1e-9, 0.0});
  Eigen::VectorXd x0 = static_equilibrium(m, Eigen::VectorXd::Zero(1)).x;
  plant.reset(0.0, x0);
  const double tau = 10.0;
  plant.set_input(Eigen::VectorXd::Constant(1, tau), {});
  for (int k = 1; k <= 10; ++k) {
    plant.advance_to(0.1 * k);
    const double q_ref = rigid_pendulum(0.0, tau, 0.1 * k);
    EXPECT_NEAR(plant.state()[49], q_ref, 1e-4) << "t = " << 0.1 * k;
  }
  EXPECT_GT(plant.state()[49], 0.3);  // it really moved
}

TEST(ErlsDynamics, FreeVibrationConservesEnergyWithoutDampingAndGravity) {
  MechanismOverrides o;
  o.zero_damping = true;
  o.zero_gravity = true;
  const Mechanism m = test::load("lshape", o);
  const Eigen::VectorXd x0 = test::two_mode_deflection(m);
  ErlsPlantOptions opt;
  opt.rtol = 1e-8;
  opt.atol_position = 1e-10;
  opt.atol_velocity = 1e-7;
  opt.max_order = 5;  // no damping: BDF2's numerical dissipation would show in the energy
  ErlsPlant plant(m, opt);
  plant.reset(0.0, x0);
  const double E0 = mechanical_energy(m, x0).total();
  ASSERT_GT(E0, 1e-3);
  double worst = 0;
  for (int k = 1; k <= 200; ++k) {
    plant.advance_to(0.01 * k);
    worst = std::max(worst, std::abs(mechanical_energy(m, plant.state()).total() - E0) / E0);
  }
  std::printf("free vibration: worst relative energy error over 2 s = %.3e\n", worst);
  EXPECT_LT(worst, 1e-3);
  // The hub is free: the arm must have swung (angular momentum exchange).
  EXPECT_GT(std::abs(plant.state()[49]) + std::abs(plant.state()[24]), 1e-6);
}

}  // namespace test_erls_dynamics
