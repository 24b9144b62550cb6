// SimRig: sensor models (noise, quantisation, delay), saturation, forwarding to
// the plant, and configuration errors.
#include "hardware/sim_rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/hardware/test_plants.h"

namespace flexlab {
namespace test_sim_rig {

using test::free_mass;

SimRigConfig one_sensor(int index, SensorModel model, std::uint64_t seed = 0) {
  SimRigConfig c;
  c.sensors.push_back(SensorSpec{index, model, {}});
  c.seed = seed;
  return c;
}

TEST(SimRig, IdealFullStateByDefault) {
  auto plant = free_mass(2.0);
  SimRig rig(plant);
  rig.reset(0.0, Eigen::Vector2d(0.5, -1.0));
  EXPECT_EQ(rig.measurement_labels(), (std::vector<std::string>{"v", "x"}));
  EXPECT_EQ(rig.true_state_labels(), (std::vector<std::string>{"v", "x"}));
  EXPECT_EQ(rig.num_actuators(), 1);
  const Measurement m = rig.read();
  EXPECT_EQ(m.t, 0.0);
  EXPECT_EQ(m.y, Eigen::Vector2d(0.5, -1.0));
  EXPECT_EQ(rig.true_state(), Eigen::Vector2d(0.5, -1.0));

  rig.write(Eigen::VectorXd::Constant(1, 4.0), {});
  rig.advance_to(0.5);  // v' = 2, x' = v
  EXPECT_EQ(rig.time(), 0.5);
  EXPECT_NEAR(rig.read().y[0], 1.5, 1e-12);
  EXPECT_NEAR(rig.read().y[1], -1.0 + 0.5 * 0.5 + 0.5 * 2.0 * 0.25, 1e-12);
}

TEST(SimRig, NoiseIsSeededAndHasTheConfiguredStd) {
  const double sigma = 0.01;
  auto sample = [&](std::uint64_t seed) {
    auto plant = free_mass(1.0);
    SimRig rig(plant, one_sensor(1, {.noise_std = sigma}, seed));
    rig.reset(0.0, Eigen::Vector2d(0.0, 0.25));
    Eigen::VectorXd y(10000);
    for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = rig.read().y[0];
    return y;
  };
  const Eigen::VectorXd a = sample(42), b = sample(42), c = sample(43);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  const double n = static_cast<double>(a.size());
  const double mean = a.mean();
  const double sd = std::sqrt((a.array() - mean).square().sum() / (n - 1));
  // Standard errors: mean σ/√n = 1e-4, std ≈ σ/√(2n) ≈ 7e-5; bounds are > 7 of them.
  EXPECT_NEAR(mean, 0.25, 1e-3);
  EXPECT_NEAR(sd, sigma, 0.1 * sigma);
  // reset() restarts the noise sequence.
  auto plant = free_mass(1.0);
  SimRig rig(plant, one_sensor(1, {.noise_std = sigma}, 42));
  rig.reset(0.0, Eigen::Vector2d(0.0, 0.25));
  const double first = rig.read().y[0];
  rig.reset(0.0, Eigen::Vector2d(0.0, 0.25));
  EXPECT_EQ(rig.read().y[0], first);
  EXPECT_EQ(first, a[0]);
}

TEST(SimRig, QuantisationRoundsToTheStep) {
  const double q = 2.0 * M_PI / 4096.0;  // a 4096-count encoder [rad]
  auto plant = free_mass(1.0);
  SimRig rig(plant, one_sensor(1, {.quantum = q}));
  for (double x : {0.0, 0.3, -0.3, 1.0, q * 10.49, q * 10.51, -q * 3.6}) {
    rig.reset(0.0, Eigen::Vector2d(0.0, x));
    const double y = rig.read().y[0];
    EXPECT_DOUBLE_EQ(y, q * std::round(x / q)) << x;
    EXPECT_LE(std::abs(y - x), 0.5 * q + 1e-15);
    EXPECT_NEAR(y / q, std::round(y / q), 1e-9);  // a whole number of counts
  }
}

TEST(SimRig, DelayShiftsByExactlyDSamples) {
  auto plant = free_mass(1.0);
  SimRig rig(plant, one_sensor(1, {.delay_samples = 3}));
  rig.reset(0.0, Eigen::Vector2d(1.0, 0.0));  // x = t
  std::vector<double> y;
  for (int k = 0; k < 10; ++k) {
    y.push_back(rig.read().y[0]);
    rig.advance_to((k + 1) * 0.1);
  }
  for (int k = 0; k < 10; ++k) {
    const double expected = k < 3 ? 0.0 : (k - 3) * 0.1;
    EXPECT_NEAR(y[static_cast<std::size_t>(k)], expected, 1e-12) << k;
  }
}

// A rate sensor on a free mass's velocity under a constant force F is an accelerometer
// reading F/m: the period's mean rate (exact here), 0 at the first read; its label is
// "d" + the state's; a reset forgets the previous state.
TEST(SimRig, RateSensorReadsTheMeanAccelerationOfThePeriod) {
  auto plant = free_mass(2.0);
  SimRigConfig c;
  c.sensors.push_back(SensorSpec{0, {}, {}, true});
  c.sensors.push_back(SensorSpec{0, {}, {}});
  SimRig rig(plant, c);
  EXPECT_EQ(rig.measurement_labels()[0], "d" + plant->state_labels()[0]);
  for (int pass = 0; pass < 2; ++pass) {
    rig.reset(0.0, Eigen::Vector2d(0.5, 0.0));
    rig.write(Eigen::VectorXd::Constant(1, 3.0), {});
    for (int k = 0; k < 5; ++k) {
      const Measurement m = rig.read();
      EXPECT_NEAR(m.y[0], k == 0 ? 0.0 : 1.5, 1e-9) << "pass " << pass << ", read " << k;
      rig.advance_to((k + 1) * 0.01);
    }
  }
}

TEST(SimRig, SaturationIsSymmetricPerActuator) {
  auto plant = free_mass(1.0);
  SimRigConfig c;
  c.torque_limit = Eigen::VectorXd::Constant(1, 1.5);
  SimRig rig(plant, c);
  EXPECT_EQ(rig.applied_torque(), Eigen::VectorXd::Zero(1));
  rig.write(Eigen::VectorXd::Constant(1, 5.0), {});
  EXPECT_EQ(rig.applied_torque()[0], 1.5);
  EXPECT_EQ(plant->input()[0], 1.5);
  rig.write(Eigen::VectorXd::Constant(1, -5.0), {});
  EXPECT_EQ(rig.applied_torque()[0], -1.5);
  rig.write(Eigen::VectorXd::Constant(1, 0.7), {});
  EXPECT_EQ(rig.applied_torque()[0], 0.7);
  // A non-finite command is not hidden by the clamp: the plant rejects it.
  EXPECT_THROW(rig.write(Eigen::VectorXd::Constant(1, std::nan("")), {}), std::invalid_argument);
}

TEST(SimRig, PlantErrorsPropagate) {
  auto plant = std::make_shared<test::DivergingPlant>(free_mass(1.0), 0.3);
  SimRig rig(plant);
  rig.advance_to(0.2);
  EXPECT_THROW(rig.advance_to(0.4), DivergenceError);
  NodalLoad bad{7, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero()};
  EXPECT_THROW(rig.write(Eigen::VectorXd::Zero(1), {bad}), std::invalid_argument);
}

TEST(SimRig, ConfigErrorsNameTheField) {
  auto expect_error = [](SimRigConfig c, const std::string& field) {
    try {
      SimRig rig(free_mass(1.0), std::move(c));
      ADD_FAILURE() << "no error, expected one on " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  expect_error(one_sensor(2, {}), "sim_rig.sensors[0].state_index");
  expect_error(one_sensor(-1, {}), "sim_rig.sensors[0].state_index");
  expect_error(one_sensor(0, {.noise_std = -1.0}), "sim_rig.sensors[0].noise_std");
  expect_error(one_sensor(0, {.quantum = std::nan("")}), "sim_rig.sensors[0].quantum");
  expect_error(one_sensor(0, {.delay_samples = -2}), "sim_rig.sensors[0].delay_samples");
  SimRigConfig dup = one_sensor(1, {});
  dup.sensors.push_back(SensorSpec{1, {.noise_std = 0.1}, {}});
  expect_error(dup, "sim_rig.sensors[1].label");
  dup.sensors[1].label = "x_noisy";
  EXPECT_NO_THROW(SimRig(free_mass(1.0), dup));
  SimRigConfig lim;
  lim.torque_limit = Eigen::Vector2d(1.0, 1.0);
  expect_error(lim, "sim_rig.torque_limit");
  lim.torque_limit = Eigen::VectorXd::Constant(1, 0.0);
  expect_error(lim, "sim_rig.torque_limit[0]");
  lim.torque_limit[0] = std::numeric_limits<double>::infinity();
  EXPECT_NO_THROW(SimRig(free_mass(1.0), lim));
  EXPECT_THROW(SimRig(nullptr), std::invalid_argument);
}

}  // namespace test_sim_rig
}  // namespace flexlab
