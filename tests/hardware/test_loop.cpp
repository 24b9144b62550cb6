// Loop: sample count and times, exact pulse impulses, saturation, divergence,
// part mismatches, the estimator's alignment and stepping.
#include "hardware/loop.h"

#include <gtest/gtest.h>

#include <cmath>

#include "control/estimator.h"
#include "control/open_loop.h"
#include "hardware/sim_rig.h"
#include "tests/hardware/test_plants.h"

namespace flexlab {
namespace test_loop {

using test::free_mass;

std::shared_ptr<OpenLoopController> zero_torque(int n = 1) {
  return std::make_shared<OpenLoopController>(n);
}

TEST(Loop, RecordsExactlyDurationOverTsSamplesAtComputedTimes) {
  auto plant = free_mass(1.0);
  auto rig = std::make_shared<SimRig>(plant);
  rig->reset(0.5, Eigen::Vector2d::Zero());
  Loop loop({.rig = rig, .controller = zero_torque(), .scenario = {.duration = 0.2, .Ts = 0.01}});
  EXPECT_EQ(loop.total_samples(), 20);
  const LoopResult r = loop.run_batch();
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.samples, 20);
  EXPECT_EQ(loop.recorder().samples(), 20);
  EXPECT_EQ(r.t_end, 0.5 + 20 * 0.01);
  EXPECT_EQ(r.overruns, 0);
  const Eigen::VectorXd t = loop.recorder().column("t");
  ASSERT_EQ(t.size(), 20);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(t[k], 0.5 + k * 0.01) << k;  // not accumulated
  EXPECT_EQ(plant->advances, 20);
  EXPECT_FALSE(loop.step());
  EXPECT_EQ(loop.recorder().samples(), 20);
}

TEST(Loop, TorquePulseGivesTheExactImpulse) {
  // x'' = u / m; a pulse of T for m·Ts changes v by exactly w·T/m.
  const double m = 2.0, T = 3.0, Ts = 0.03;
  for (int periods : {1, 3, 7}) {
    auto plant = free_mass(m);
    auto rig = std::make_shared<SimRig>(plant);
    Scenario s{.duration = 1.2, .Ts = Ts};
    // 0.33 = 11 periods; 11 * 0.03 = 0.32999999999999996 (a boundary below the decimal).
    s.torque_pulses.push_back({0.33, periods * Ts, Eigen::VectorXd::Constant(1, T)});
    Loop loop({.rig = rig, .controller = zero_torque(), .scenario = s});
    ASSERT_TRUE(loop.run_batch().ok);
    const double w = periods * Ts;
    EXPECT_NEAR(plant->state()[0], w * T / m, 1e-12) << periods;
    const Eigen::VectorXd tau = loop.recorder().column("tau.0");
    const Eigen::VectorXd dist = loop.recorder().column("dist.0");
    const Eigen::VectorXd cmd = loop.recorder().column("cmd.0");
    for (int k = 0; k < tau.size(); ++k) {
      const bool on = k >= 11 && k < 11 + periods;
      EXPECT_EQ(tau[k], on ? T : 0.0) << "k=" << k << " periods=" << periods;
      EXPECT_EQ(dist[k], tau[k]);
      EXPECT_EQ(cmd[k], 0.0);
    }
    const Eigen::VectorXd v = loop.recorder().column("true.v");
    EXPECT_EQ(v[11], 0.0);  // the pulse acts from the period starting at 0.33
    EXPECT_NEAR(v[12], Ts * T / m, 1e-12);
  }
}

TEST(Loop, LoadPulseReachesThePlant) {
  auto plant = free_mass(1.0);
  auto rig = std::make_shared<SimRig>(plant);
  Scenario s{.duration = 0.5, .Ts = 0.01};
  s.load_pulses.push_back({0.1, 0.05, NodalLoad{1, Eigen::Vector3d(2.0, 0, 0), Eigen::Vector3d::Zero()}});
  Loop loop({.rig = rig, .controller = zero_torque(), .scenario = s});
  ASSERT_TRUE(loop.run_batch().ok);
  EXPECT_NEAR(plant->state()[0], 0.05 * 2.0, 1e-12);
}

/// Commands u = gain · y[index]: shows what the controller saw.
struct EchoController : Controller {
  double gain = 1.0;
  int index = 1;  // the free mass measures [v, x]
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  std::string name() const override { return "echo"; }
  int num_actuators() const override { return 1; }
  void reset(double) override {}
  const Eigen::VectorXd& update(double, const Eigen::VectorXd& y, const Eigen::VectorXd&) override {
    u(0) = gain * y(index);
    return u;
  }
};

TEST(Loop, MeasurementPulseIsSeenByTheControllerNotThePlant) {
  // A free mass at rest under an echo controller: y.x − true.x is the pulse for exactly
  // its periods, and the controller commanded what it saw (y.x).
  auto plant = free_mass(1.0);
  auto rig = std::make_shared<SimRig>(plant);
  Scenario s{.duration = 0.5, .Ts = 0.01};
  s.measurement_pulses.push_back({0.1, 0.05, "x", 0.03});
  auto echo = std::make_shared<EchoController>();
  Loop loop({.rig = rig, .controller = echo, .scenario = s});
  ASSERT_TRUE(loop.run_batch().ok);
  const Eigen::VectorXd y = loop.recorder().column("y.x"), cmd = loop.recorder().column("cmd.0");
  const Eigen::VectorXd x = loop.recorder().column("true.x");
  for (int k = 0; k < y.size(); ++k) {
    const bool on = k >= 10 && k < 15;
    EXPECT_NEAR(y[k] - x[k], on ? 0.03 : 0.0, 1e-15) << k;
    EXPECT_EQ(cmd[k], y[k]) << k;  // the echo commands what it saw
  }
  // The echo's own command pushed the mass (1 N·0.03 for 5 periods): the plant moved by
  // the command, not by the sensor pulse itself — with gain 0 it would not move at all.
  auto plant0 = free_mass(1.0);
  auto rig0 = std::make_shared<SimRig>(plant0);
  auto silent = std::make_shared<EchoController>();
  silent->gain = 0;
  Loop quiet({.rig = rig0, .controller = silent, .scenario = s});
  ASSERT_TRUE(quiet.run_batch().ok);
  EXPECT_EQ(plant0->state().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(x[x.size() - 1], 0.0);
}

TEST(Loop, MeasurementPulseOnAnUnknownSensorIsRefused) {
  auto rig = std::make_shared<SimRig>(free_mass(1.0));
  Scenario s{.duration = 0.5, .Ts = 0.01};
  s.measurement_pulses.push_back({0.1, 0.05, "q", 0.03});
  try {
    Loop loop({.rig = rig, .controller = zero_torque(), .scenario = s});
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("scenario.measurement_pulses[0].measurement:", 0), 0u) << e.what();
  }
}

TEST(Loop, SaturationCapsTheAppliedTorque) {
  auto plant = free_mass(1.0);
  SimRigConfig c;
  c.torque_limit = Eigen::VectorXd::Constant(1, 1.0);
  auto rig = std::make_shared<SimRig>(plant, c);
  Scenario s{.duration = 0.3, .Ts = 0.01};
  s.torque_pulses.push_back({0.1, 0.1, Eigen::VectorXd::Constant(1, -5.0)});
  auto ctrl = std::make_shared<OpenLoopController>(Eigen::VectorXd::Constant(1, 3.0));
  Loop loop({.rig = rig, .controller = ctrl, .scenario = s});
  ASSERT_TRUE(loop.run_batch().ok);
  const Eigen::VectorXd tau = loop.recorder().column("tau.0");
  const Eigen::VectorXd cmd = loop.recorder().column("cmd.0");
  for (int k = 0; k < tau.size(); ++k) {
    EXPECT_EQ(cmd[k], 3.0);
    EXPECT_EQ(tau[k], (k >= 10 && k < 20) ? -1.0 : 1.0) << k;  // 3 → 1, 3 − 5 → −1
  }
  EXPECT_NEAR(plant->state()[0], 0.1 * 1.0 - 0.1 * 1.0 + 0.1 * 1.0, 1e-12);
}

TEST(Loop, DivergenceStopsTheRunAndKeepsTheGoodSamples) {
  auto plant = std::make_shared<test::DivergingPlant>(free_mass(1.0), 0.3);
  auto rig = std::make_shared<SimRig>(plant);
  const double Ts = 0.01;
  Loop loop({.rig = rig, .controller = zero_torque(), .scenario = {.duration = 1.0, .Ts = Ts}});
  const LoopResult r = loop.run_batch();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("test plant diverged at t=0.3"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("rig.advance_to"), std::string::npos) << r.error;
  EXPECT_NEAR(r.t_end, 0.3, 1e-12);
  // Periods 0 … 30 ran (the 31st, from 0.30, failed while advancing to 0.31).
  EXPECT_NEAR(static_cast<double>(r.samples), 0.3 / Ts, 1.0);
  EXPECT_EQ(loop.recorder().samples(), r.samples);
  EXPECT_EQ(loop.recorder().column("t").size(), r.samples);
  EXPECT_TRUE(loop.finished());
  EXPECT_FALSE(loop.step());
  EXPECT_EQ(loop.result().samples, r.samples);
}

TEST(Loop, NonFiniteCommandStopsTheRun) {
  struct NanController : OpenLoopController {
    NanController() : OpenLoopController(1) {}
    const Eigen::VectorXd& update(double t, const Eigen::VectorXd&, const Eigen::VectorXd&) override {
      u[0] = t >= 0.05 ? std::nan("") : 0.0;
      return u;
    }
    Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  };
  auto rig = std::make_shared<SimRig>(free_mass(1.0));
  Loop loop({.rig = rig, .controller = std::make_shared<NanController>(),
             .scenario = {.duration = 1.0, .Ts = 0.01}});
  const LoopResult r = loop.run_batch();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("non-finite"), std::string::npos) << r.error;
  EXPECT_EQ(r.samples, 5);
}

TEST(Loop, MismatchedPartsAreRejectedAtConstruction) {
  auto rig = std::make_shared<SimRig>(free_mass(1.0));
  const Scenario ok{.duration = 1.0, .Ts = 0.01};
  try {
    Loop loop({.rig = rig, .controller = zero_torque(2), .scenario = ok});
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("controller 'open_loop' has 2 actuators"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rig has 1"), std::string::npos) << msg;
  }
  Scenario bad = ok;
  bad.torque_pulses.push_back({0.0, 0.1, Eigen::Vector2d(1.0, 1.0)});
  try {
    Loop loop({.rig = rig, .controller = zero_torque(), .scenario = bad});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("scenario.torque_pulses[0].torque:", 0), 0u) << e.what();
  }
  EXPECT_THROW(Loop({.rig = rig, .controller = zero_torque(), .scenario = {.duration = 1.0}}),
               std::invalid_argument);
  EXPECT_THROW(Loop({.rig = nullptr, .controller = zero_torque(), .scenario = ok}),
               std::invalid_argument);
  EXPECT_THROW(Loop({.rig = rig, .controller = nullptr, .scenario = ok}), std::invalid_argument);
}

// Predicts the free mass exactly from u: x̂(t_{k+1}) = Ad x̂(t_k) + Bd u. Records the
// inputs it saw.
class MassPredictor : public Estimator {
 public:
  MassPredictor(double m, double Ts) : m_(m), Ts_(Ts) {}
  std::string name() const override { return "mass_predictor"; }
  void reset(double, const Eigen::VectorXd& x0) override { x_ = x0; }
  void update(double, const Eigen::VectorXd&, const Eigen::VectorXd& u) override {
    inputs.push_back(u[0]);
    const double a = u[0] / m_;
    x_ = Eigen::Vector2d(x_[0] + a * Ts_, x_[1] + x_[0] * Ts_ + 0.5 * a * Ts_ * Ts_);
  }
  const Eigen::VectorXd& estimate() const override { return x_; }
  std::vector<std::string> labels() const override { return {"v", "x"}; }
  std::vector<double> inputs;

 private:
  double m_, Ts_;
  Eigen::VectorXd x_ = Eigen::Vector2d::Zero();
};

TEST(Loop, EstimatorSeesTheAppliedTorqueAndIsRecordedAtItsTime) {
  const double Ts = 0.01;
  auto plant = free_mass(1.0);
  SimRigConfig c;
  c.torque_limit = Eigen::VectorXd::Constant(1, 2.0);
  auto rig = std::make_shared<SimRig>(plant, c);
  rig->reset(0.0, Eigen::Vector2d(0.1, 0.2));
  Scenario s{.duration = 0.5, .Ts = Ts};
  s.torque_pulses.push_back({0.1, 0.1, Eigen::VectorXd::Constant(1, 10.0)});
  auto est = std::make_shared<MassPredictor>(1.0, Ts);
  Loop loop({.rig = rig, .controller = zero_torque(), .scenario = s, .estimator = est,
             .x0_hat = Eigen::Vector2d(0.1, 0.2)});
  ASSERT_TRUE(loop.run_batch().ok);
  ASSERT_EQ(est->inputs.size(), 50u);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(est->inputs[k], (k >= 10 && k < 20) ? 2.0 : 0.0);
  const Recorder& rec = loop.recorder();
  EXPECT_LT((rec.column("est.v") - rec.column("true.v")).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((rec.column("est.x") - rec.column("true.x")).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(Loop({.rig = rig, .controller = zero_torque(), .scenario = s, .estimator = est,
                     .x0_hat = Eigen::Vector3d::Zero()}),
               std::invalid_argument);
}

TEST(Loop, StepRunsOnePeriodAtATime) {
  auto plant = free_mass(1.0);
  auto rig = std::make_shared<SimRig>(plant);
  Loop loop({.rig = rig, .controller = zero_torque(), .scenario = {.duration = 0.05, .Ts = 0.01}});
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(loop.next_time(), k * 0.01);
    EXPECT_TRUE(loop.step());
    EXPECT_EQ(loop.recorder().samples(), k + 1);
    EXPECT_EQ(plant->time(), (k + 1) * 0.01);
  }
  EXPECT_TRUE(loop.finished());
  EXPECT_FALSE(loop.step());
  EXPECT_TRUE(loop.result().ok);
}

TEST(Loop, ReferenceReachesTheController) {
  struct Echo : OpenLoopController {
    Echo() : OpenLoopController(1) {}
    const Eigen::VectorXd& update(double, const Eigen::VectorXd&, const Eigen::VectorXd& r) override {
      last = r;
      return torque();
    }
    std::vector<std::string> signal_labels() const override { return {"r_seen"}; }
    const Eigen::VectorXd& signals() const override { return last; }
    Eigen::VectorXd last;
  };
  Scenario s{.duration = 0.1, .Ts = 0.01};
  s.reference_initial = Eigen::VectorXd::Constant(1, 1.0);
  s.reference.push_back({0.05, Eigen::VectorXd::Constant(1, 2.0), 0.0});
  Loop loop({.rig = std::make_shared<SimRig>(free_mass(1.0)), .controller = std::make_shared<Echo>(),
             .scenario = s});
  ASSERT_TRUE(loop.run_batch().ok);
  const Eigen::VectorXd ref = loop.recorder().column("ref.0");
  const Eigen::VectorXd seen = loop.recorder().column("ctrl.r_seen");
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(ref[k], k < 5 ? 1.0 : 2.0);
    EXPECT_EQ(seen[k], ref[k]);
  }
}

}  // namespace test_loop
}  // namespace flexlab
