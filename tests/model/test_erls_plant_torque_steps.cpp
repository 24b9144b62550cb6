// ErlsPlant with a torque held over 1 ms periods (zero-order hold): the default
// plant, which does not restart CVODE at torque changes (the rigid part of each
// step goes through the known offset c(t), erls_plant.h), against a tightly
// toleranced plant that restarts at every change; the drift the offset
// removes; state() continuity at input changes and restarts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "model/equilibrium.h"
#include "model/erls_plant.h"
#include "test_support.h"

using namespace flexlab;

namespace test_erls_plant_torque_steps {

struct Trace {
  std::vector<double> q, u19;
};

// The benchmark's swing: gravity compensation on the rigid arm plus 1 N·m sin 2t,
// from the horizontal equilibrium, torque updated every 1 ms, for T seconds.
Trace swing(const Mechanism& m, const ErlsPlantOptions& o, double T) {
  ErlsPlant plant(m, o);
  const Equilibrium eq = static_equilibrium(m, Eigen::VectorXd::Zero(1));
  plant.reset(0.0, eq.x);
  const int iq = m.state_index("q"), iu = m.state_index("u19");
  Trace tr;
  for (int k = 0; k < static_cast<int>(std::lround(T / 1e-3)); ++k) {
    const double tau = eq.torque[0] * std::cos(plant.state()[iq]) + std::sin(2.0 * k * 1e-3);
    plant.set_input(Eigen::VectorXd::Constant(1, tau), {});
    plant.advance_to((k + 1) * 1e-3);
    tr.q.push_back(plant.state()[iq]);
    tr.u19.push_back(plant.state()[iu]);
  }
  return tr;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(ErlsPlantTorqueSteps, NoRestartMatchesTightRestartingReference) {
  const Mechanism m = test::load("lshape");
  ErlsPlantOptions tight;
  tight.input_compensation = false;  // restart at every torque change
  tight.rtol = 1e-9;
  tight.atol_position = 1e-10;
  tight.atol_velocity = 1e-7;
  const Trace ref = swing(m, tight, 1.0);
  const Trace fast = swing(m, {}, 1.0);
  ErlsPlantOptions lagging;  // neither restart nor offset: the torque acts ~half a step late
  lagging.input_compensation = false;
  lagging.reset_on_input_change = false;
  const Trace lag = swing(m, lagging, 1.0);
  const double dq = max_diff(fast.q, ref.q), du = max_diff(fast.u19, ref.u19), dq_lag = max_diff(lag.q, ref.q);
  std::printf("torque steps over 1 s: default |dq| %.2e rad, |du19| %.2e m; without offset or restart |dq| %.2e rad\n",
              dq, du, dq_lag);
  // Measured: 5e-6 rad and 6e-7 m (q swings to 0.7 rad, u19 to ~1.5e-4 m); 1.9e-4 rad.
  EXPECT_LT(dq, 2e-5);
  EXPECT_LT(du, 2e-6);
  EXPECT_GT(dq_lag, 5.0 * dq);
}

TEST(ErlsPlantTorqueSteps, StateIsContinuousAtInputChangesAndRestarts) {
  const Mechanism m = test::load("lshape");
  ErlsPlant plant(m);
  const Equilibrium eq = static_equilibrium(m, Eigen::VectorXd::Zero(1));
  plant.reset(0.0, eq.x);
  plant.set_input(eq.torque, {});
  plant.advance_to(0.01);
  const Eigen::VectorXd before = plant.state();
  plant.set_input(eq.torque + Eigen::VectorXd::Constant(1, 3.0), {});  // torque step: no restart
  EXPECT_EQ(plant.state(), before);
  plant.set_input(eq.torque + Eigen::VectorXd::Constant(1, 3.0), {{m.tip_node + 1, {0, -2, 0}, {0, 0, 0}}});
  EXPECT_EQ(plant.state(), before);  // load step: restart from the same state
  plant.advance_to(0.010001);
  // 1 µs later: the hub rate has changed by q̈ · 1 µs (the hub alone reacts
  // first: 3 N·m on its ~2e-4 kg·m² is 1.5e4 rad/s²), nothing jumped.
  EXPECT_LT((plant.state() - before).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_GT(std::abs(plant.state()[24] - before[24]), 0.0);
}

TEST(ErlsPlantTorqueSteps, HeldEquilibriumTorqueKeepsTheEquilibrium) {
  // The gravity torque held at the horizontal for 6 s: the offset c = s/J grows
  // by ~22 rad/s each second while the arm stays put (w = q̇ − c = −c), passes
  // 100 rad/s after ~4.5 s and the plant restarts from x. The equilibrium must
  // survive all of it.
  const Mechanism m = test::load("lshape");
  const Equilibrium eq = static_equilibrium(m, Eigen::VectorXd::Zero(1));
  ErlsPlant plant(m);
  plant.reset(0.0, eq.x);
  for (int k = 0; k < 6000; ++k) {
    plant.set_input(eq.torque, {});
    plant.advance_to((k + 1) * 1e-3);
  }
  const Eigen::VectorXd d = plant.state() - eq.x;
  // Measured: 1e-12 and 2e-13.
  EXPECT_LT(d.head(25).cwiseAbs().maxCoeff(), 1e-9);   // rates [m/s, rad/s]
  EXPECT_LT(d.tail(25).cwiseAbs().maxCoeff(), 1e-11);  // u [m, rad], q [rad]
}

}  // namespace test_erls_plant_torque_steps
