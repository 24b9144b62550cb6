// The thesis's chapter-6 experiment (Figs. 6.2 … 6.7), run from its config through
// the same runner as `flexlab run`: a −2 N tangential tip force for 1 s at
// q_ref = 90° with Θ = 5 deg/(N·s) must move the arm to 80° ± 0.5° (Θ·∫f dt = −10°)
// with the torque within ±2.5 N·m; the filtered force estimate follows the applied
// force (its lag and error are printed for docs/experiments.md); before the push
// the estimate is zero and the reference does not move.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "hardware/experiment.h"
#include "model/json_fields.h"

using namespace flexlab;

TEST(ThesisFig6_5, AOneSecondPushMovesTheArmTenDegreesWithinTheTorqueBand) {
  const std::string dir = FLEXLAB_CONFIG_DIR;
  const ExperimentResult r = run_experiment(json_load_file(dir + "/experiments/fig6_5_hybrid.json"), dir);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const Recorder& rec = r.runs.at(0).loop->recorder();
  const Eigen::VectorXd t = rec.column("t"), q = rec.column("true.q"), tau = rec.column("tau.0");
  const Eigen::VectorXd f_hat = rec.column("ctrl.force.estimate"), delta = rec.column("ctrl.hybrid.delta");
  const double deg = 180 / std::numbers::pi;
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
  std::printf("fig6_5: final q %.3f deg, shift %.3f deg, |tau| max %.3f N m, estimate error in the push %.3f N, "
              "lag to half the force %.3f s\n",
              q[n - 1] * deg, delta[n - 1] * deg, tau.cwiseAbs().maxCoeff(), err, t_half);
}
