// The thesis's chapter-6 experiment (Figs. 6.2 … 6.7), run from its config through
// the same runner as `flexlab run`: a −2 N tangential tip force for 1 s at
// q_ref = 90° with Θ = 5 deg/(N·s) must move the arm to 80° ± 0.5° (Θ·∫f dt = −10°)
// with the torque within ±2.5 N·m; the filtered force estimate follows the applied
// force (its lag and error are printed for docs/experiments.md); before the push
// the estimate is zero and the reference does not move. At rest with an encoder of
// 2^16 counts per turn and a noisy strain channel (fig6_hybrid_noise) the reference
// drifts by less than 0.1° in 10 s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"

using namespace flexlab;

namespace test_thesis_hybrid {

const std::string kConfig = FLEXLAB_CONFIG_DIR;
const double kDeg = 180 / std::numbers::pi;

nlohmann::json config(const std::string& name) { return json_load_file(kConfig + "/experiments/" + name + ".json"); }

// Both inner loops: the LQR (full state) and, as the thesis has it ("tracking joint
// position control based on PID controller"), the PID that settles (on q only).
class ThesisFig6_5Inner : public ::testing::TestWithParam<const char*> {};

TEST_P(ThesisFig6_5Inner, AOneSecondPushMovesTheArmTenDegreesWithinTheTorqueBand) {
  static const ExperimentResult r = run_experiment(config("fig6_5_hybrid"), kConfig);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const std::string label = std::string(GetParam()) + "_nonlinear";
  const ExperimentRun* run = nullptr;
  for (const auto& x : r.runs) {
    if (x.plant == label) run = &x;
  }
  ASSERT_NE(run, nullptr) << label;
  const Recorder& rec = run->loop->recorder();
  const Eigen::VectorXd t = rec.column("t"), q = rec.column("true.q"), tau = rec.column("tau.0");
  const Eigen::VectorXd f_hat = rec.column("ctrl.force.estimate"), delta = rec.column("ctrl.hybrid.delta");
  const double deg = kDeg;
  const Eigen::Index n = t.size();
  EXPECT_NEAR(q[n - 1] * deg, 80.0, 0.5) << "final angle";
  EXPECT_NEAR(delta[n - 1] * deg, -10.0, 0.5) << "final reference shift";
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), 2.5 + 1e-9);
  // Before the push (t < 1 s): no force seen, no shift.
  double before = 0, shift_before = 0;
  for (Eigen::Index k = 0; k < n && t[k] < 1.0; ++k) {
    before = std::max(before, std::abs(f_hat[k]));
    shift_before = std::max(shift_before, std::abs(delta[k]));
  }
  EXPECT_LT(before, 0.01);
  EXPECT_LT(shift_before * deg, 1e-3);
  // During the push, after the filter's rise (t in [1.3, 2.0)): the estimate is the
  // tangential force −2 N to within 10 %; its lag: the time to reach −1 N.
  double err = 0, t_half = -1;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (t[k] >= 1.3 && t[k] < 2.0) err = std::max(err, std::abs(f_hat[k] + 2.0));
    if (t_half < 0 && t[k] >= 1.0 && f_hat[k] <= -1.0) t_half = t[k] - 1.0;
  }
  EXPECT_LT(err, 0.2);
  EXPECT_GT(t_half, 0.0);
  EXPECT_LT(t_half, 0.2);
  std::printf("fig6_5 (%s inner loop): final q %.3f deg, shift %.3f deg, |tau| max %.3f N m, estimate error in the push %.3f N, "
              "lag to half the force %.3f s\n", GetParam(),
              q[n - 1] * deg, delta[n - 1] * deg, tau.cwiseAbs().maxCoeff(), err, t_half);
}

INSTANTIATE_TEST_SUITE_P(ThesisFig6_5, ThesisFig6_5Inner, ::testing::Values("lqr", "pid"));

TEST(ThesisFig6_5, AtRestWithSensorNoiseTheReferenceDoesNotDrift) {
  const ExperimentResult r = run_experiment(config("fig6_hybrid_noise"), kConfig);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const Recorder& rec = r.runs.at(0).loop->recorder();
  const Eigen::VectorXd t = rec.column("t"), delta = rec.column("ctrl.hybrid.delta"), f = rec.column("ctrl.force.estimate");
  const double deg = kDeg;
  EXPECT_GE(t[t.size() - 1], 9.99);
  EXPECT_LT(delta.cwiseAbs().maxCoeff() * deg, 0.1);
  std::printf("fig6_hybrid_noise: max |shift| %.4f deg over %.1f s, max |f estimate| %.4f N\n",
              delta.cwiseAbs().maxCoeff() * deg, t[t.size() - 1], f.cwiseAbs().maxCoeff());
}

// The same push with radial (+y) and axial (+z) parts added, F = (2, 3, 3) N fixed in
// space at the tip. The axial part makes no torque about the axis; the tangential
// part at angle q is F_t = −F_x sin q + F_y cos q (−2 N at 90°, −1.45 N at 80°), so the
// estimate must follow F_t(q(t)) and the shift must be Θ∫F_t dt along the recorded motion.
TEST(ThesisFig6_5, AForceWithRadialAndAxialPartsIsEstimatedByItsTangentialPart) {
  nlohmann::json c = config("fig6_5_hybrid");
  c.erase("variants");  // the LQR inner loop only
  c["scenario"]["load_pulses"][0]["force"] = {2.0, 3.0, 3.0};
  const ExperimentResult r = run_experiment(c, kConfig);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const Recorder& rec = r.runs.at(0).loop->recorder();
  const Eigen::VectorXd t = rec.column("t"), q = rec.column("true.q"), f = rec.column("ctrl.force.estimate"),
                        delta = rec.column("ctrl.hybrid.delta");
  const double deg = kDeg, Ts = 1e-3, theta = 5 / deg;
  double err = 0, impulse = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    const bool pushed = t[k] >= 1.0 - 1e-9 && t[k] < 2.0 - 1e-9;
    const double ft = pushed ? -2.0 * std::sin(q[k]) + 3.0 * std::cos(q[k]) : 0.0;
    impulse += ft * Ts;
    if (t[k] >= 1.3 && t[k] < 2.0) err = std::max(err, std::abs(f[k] - ft));
  }
  EXPECT_LT(err, 0.1);
  EXPECT_NEAR(delta[delta.size() - 1], theta * impulse, 0.05 / deg);
  std::printf("fig6_5 with F = (2, 3, 3) N: estimate − F_t(q) within %.3f N in the push; shift %.3f deg, "
              "Θ∫F_t dt %.3f deg\n", err, delta[delta.size() - 1] * deg, theta * impulse * deg);
}

// The same push with the force estimated from a joint accelerometer (a sensor on the
// derivative of dq, 0.05 rad/s² of noise) instead of the encoder's second difference,
// and the PID of fig4_9 as the inner loop (it needs only q): the arm still ends at
// 80° ± 0.5° within ±2.5 N·m.
TEST(ThesisFig6_5, AJointAccelerometerEstimatesTheForceToo) {
  nlohmann::json c = config("fig6_5_hybrid");
  c.erase("variants");
  c["sensors"] = nlohmann::json::parse(R"([{"state": "q", "quantum": 9.587379924285257e-05},
                                           {"state": "dq", "derivative": true, "noise_std": 0.05}])");
  c["controller"]["estimator"]["source"] = "accelerometer";
  c["controller"]["band"] = 0.02;
  c["controller"]["inner"] = nlohmann::json::parse(R"({"type": "pid", "measurement": "q", "kp": 39.0, "ki": 25.0,
      "kd": 3.5, "n": 10, "tf": 0.05, "bias": "equilibrium", "torque_limit": 2.5})");
  const ExperimentResult r = run_experiment(c, kConfig);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const Recorder& rec = r.runs.at(0).loop->recorder();
  ASSERT_TRUE(rec.has_column("y.ddq"));
  const Eigen::VectorXd t = rec.column("t"), q = rec.column("true.q"), f = rec.column("ctrl.force.estimate"),
                        tau = rec.column("tau.0");
  const double deg = kDeg;
  double err = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (t[k] >= 1.3 && t[k] < 2.0) err = std::max(err, std::abs(f[k] + 2.0));
  }
  EXPECT_NEAR(q[q.size() - 1] * deg, 80.0, 0.5);
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), 2.5 + 1e-9);
  EXPECT_LT(err, 0.2);
  std::printf("fig6_5 with an accelerometer and PID: final q %.3f deg, estimate error in the push %.3f N\n",
              q[q.size() - 1] * deg, err);
}

}  // namespace test_thesis_hybrid
