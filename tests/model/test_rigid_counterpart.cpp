// The rigid counterpart of the L-shape (model/rigid_counterpart.h) against the thin-
// bar formulas of its two links (0.5 m, 30 × 10 mm steel): the inertia about the
// motor axis J = m L²/3 + m L² + m w²/12 + m (w² + t²)/12 (link 1 about its end, link
// 2 at L from the axis, each section's own inertia about the axis), the gravity torque
// −g (m L/2 + m L) cos q (gravity −y, the arm in the x–y plane), and the tip's
// moment arm L1 = 0.5 m at every angle.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "model/rigid_counterpart.h"
#include "test_support.h"

using namespace flexlab;
using flexlab::test::load;

TEST(RigidCounterpart, LShapeIsTwoThinBars) {
  const Mechanism m = load("lshape");
  const double L = 0.5, w = 0.03, t = 0.01, mass = 7850 * w * t * L, g = 9.81;
  const double J = mass * L * L / 3 + mass * L * L + mass * w * w / 12 + mass * (w * w + t * t) / 12;
  for (double deg : {0.0, 30.0, 90.0, 135.0, -60.0}) {
    const double q = deg * std::numbers::pi / 180;
    const RigidCounterpart rc = rigid_counterpart(m, q);
    EXPECT_NEAR(rc.J, J, 1e-3 * J) << deg;
    EXPECT_NEAR(rc.tau_g, -g * (mass * L / 2 + mass * L) * std::cos(q), 1e-9 * g * mass) << deg;
    EXPECT_NEAR(rc.arm, 0.5, 1e-12) << deg;
  }
  MechanismOverrides o;
  o.zero_gravity = true;
  EXPECT_EQ(rigid_counterpart(load("lshape", o), 0.3).tau_g, 0.0);
  EXPECT_THROW(rigid_counterpart(load("two_link"), 0.0), std::invalid_argument);
  EXPECT_THROW(rigid_counterpart(m, 0.0, 99), std::invalid_argument);
}
