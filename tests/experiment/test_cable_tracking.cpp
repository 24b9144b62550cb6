// Feriba-3 trajectory tracking (thesis ch. 7): the LQR gains against the thesis's K
// matrices 7-17 / 7-19 and the closed-form double-integrator LQR; the shipped
// experiments (Figs. 7.3 … 7.6) through the same runner as `flexlab run`: LQR error a
// fraction of the open loop's under the elastic plant with a 20 % mass mismatch,
// tensions within limits and in equilibrium with the wrench; infeasible wrenches
// flagged; config errors naming the field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "hardware/experiment/cable/cable_experiment.h"
#include "hardware/experiment/cable/cable_tracking_controller.h"
#include "hardware/experiment/experiment.h"
#include "model/cable_robot.h"
#include "model/json_fields.h"

using namespace flexlab;
using nlohmann::json;

namespace test_cable_tracking {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

CableRobot feriba3() { return load_cable_robot(kConfig + "/robots/feriba3.json"); }

json config(const std::string& name) { return json_load_file(kConfig + "/experiments/" + name + ".json"); }

// The closed-form LQR of one axis ẍ = u / m with cost q_p x² + q_v v² + l u²:
// k_p = sqrt(q_p / l), k_v = sqrt((q_v + 2 m sqrt(q_p l)) / l) (from the 2×2 Riccati
// equation by hand), independent of the SLICOT solver behind cable_lqr_gain.
Eigen::Vector2d axis_gain(double m, double qp, double qv, double l) {
  return {std::sqrt(qp / l), std::sqrt((qv + 2 * m * std::sqrt(qp * l)) / l)};
}

const ExperimentRun& run_named(const ExperimentResult& r, const std::string& label) {
  for (const auto& run : r.runs) {
    if (run.plant == label) return run;
  }
  throw std::out_of_range("no run " + label);
}

TEST(CableLqr, GainsEqualTheClosedFormDoubleIntegratorLqr) {
  const CableRobot robot = feriba3();
  Eigen::VectorXd q(6), l(3);
  q << 2.5e6, 1.2e6, 1.8e3, 1.6e3, 0.7e3, 3;
  l << 1, 2.5, 0.5;
  const Eigen::MatrixXd K = cable_lqr_gain(robot, q, l);
  ASSERT_EQ(K.rows(), 3);
  ASSERT_EQ(K.cols(), 6);
  const double mass[3] = {robot.mass, robot.mass, robot.inertia};
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector2d k = axis_gain(mass[a], q[a], q[a + 3], l[a]);
    EXPECT_NEAR(K(a, a), k[0], 1e-8 * k[0]) << "axis " << a;
    EXPECT_NEAR(K(a, a + 3), k[1], 1e-8 * k[1]) << "axis " << a;
    for (int j = 0; j < 6; ++j) {
      if (j != a && j != a + 3) {
        EXPECT_NEAR(K(a, j), 0.0, 1e-9) << "axis " << a << " entry " << j;
      }
    }
  }
}

TEST(CableLqr, GainsMatchTheThesisKMatricesWhereMAndIDetermineThem) {
  // Eq. 7-17 (weights 7-16) and 7-19 (weights 7-18), L = I. The position entries
  // depend on Q alone, the translational velocity entries on m = 0.1 kg: they match.
  // The ω entries (2.07, 2.62) do not follow from I = 4.5e-5 kg·m² (docs/cable_robot.md).
  const CableRobot robot = feriba3();
  struct Case {
    Eigen::VectorXd q;
    double kx, ky, kvx, ktheta, komega;
  };
  Eigen::VectorXd q1(6), q2(6);
  q1 << 2.5e6, 2.5e6, 1.8e3, 1.6e3, 1.6e3, 3;
  q2 << 1.6e6, 1.6e6, 3.9e3, 1e3, 1e3, 5;
  const Case cases[2] = {{q1, 1581.84, 1581.4, 43.77, 42.43, 2.07}, {q2, 1264.91, 1264.91, 35.40, 62.45, 2.62}};
  for (const Case& c : cases) {
    const Eigen::MatrixXd K = cable_lqr_gain(robot, c.q, Eigen::Vector3d::Ones());
    std::printf("K: kx %.2f (thesis %.2f)  ky %.2f (%.2f)  kvx %.2f (%.2f)  kvy %.2f  ktheta %.2f (%.2f)  "
                "komega %.3f (%.2f)\n",
                K(0, 0), c.kx, K(1, 1), c.ky, K(0, 3), c.kvx, K(1, 4), K(2, 2), c.ktheta, K(2, 5), c.komega);
    // The thesis prints 1581.84 and 1581.4 for two entries that are equal by symmetry
    // and both sqrt(2.5e6) = 1581.14: within 0.05 % of either.
    EXPECT_NEAR(K(0, 0), c.kx, 5e-4 * c.kx);
    EXPECT_NEAR(K(1, 1), c.ky, 5e-4 * c.ky);
    EXPECT_NEAR(K(0, 3), c.kvx, 0.006);  // printed to 2 decimals
    EXPECT_NEAR(K(1, 4), c.kvx, 0.006);
    EXPECT_NEAR(K(2, 2), c.ktheta, 0.006);
    // ω: the stated I gives a smaller gain; the inertia that reproduces the thesis's
    // entry is two orders of magnitude larger (solved from the closed form).
    EXPECT_LT(K(2, 5), 0.9 * c.komega);
    const double I_fit = (c.komega * c.komega - c.q[5]) / (2 * std::sqrt(c.q[2]));
    std::printf("  the thesis's komega %.2f needs I = %.4f kg m^2 (stated 4.5e-5)\n", c.komega, I_fit);
    EXPECT_GT(I_fit, 100 * robot.inertia);
  }
}

TEST(CableLqr, BadWeightsNameTheField) {
  const CableRobot robot = feriba3();
  try {
    cable_lqr_gain(robot, Eigen::VectorXd::Ones(5), Eigen::Vector3d::Ones());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("Q:", 0), 0u) << e.what();
  }
  try {
    cable_lqr_gain(robot, Eigen::VectorXd::Ones(6), Eigen::Vector3d(1, 0, 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("L[1]:", 0), 0u) << e.what();
  }
}

class CableExperiments : public ::testing::TestWithParam<const char*> {};

TEST_P(CableExperiments, LqrTracksAFractionOfTheOpenLoopErrorWithTensionsInLimits) {
  const json c = config(GetParam());
  const ExperimentResult r = run_experiment(c, kConfig);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const json& tr = r.summary["tracking"];
  const CableRobot robot = feriba3();
  for (const char* plant : {"rigid", "elastic"}) {
    const std::string p = plant;
    const json& lqr = tr["lqr_" + p];
    const json& ol = tr["open_loop_" + p];
    for (const char* axis : {"x", "y", "theta"}) {
      const double e_lqr = lqr[axis]["rms_error"].get<double>(), e_ol = ol[axis]["rms_error"].get<double>();
      std::printf("%s %s %s: RMS error LQR %.3e, open loop %.3e (max %.3e / %.3e)\n", GetParam(), plant, axis,
                  e_lqr, e_ol, lqr[axis]["max_error"].get<double>(), ol[axis]["max_error"].get<double>());
      // Under a 20 % heavier plant the open loop drifts; the LQR holds the path.
      EXPECT_LT(e_lqr, 0.2 * e_ol) << plant << " " << axis;
    }
    // Thesis Figs. 7.5 / 7.6: the tensions stay within [0.5, 3.5] N.
    for (const std::string& run : {"lqr_" + p, "open_loop_" + p, "lqr_nominal_" + p}) {
      EXPECT_EQ(tr[run]["infeasible_periods"].get<long>(), 0) << run;
      EXPECT_GE(tr[run]["tension_min"].get<double>(), robot.tension_min - 1e-12) << run;
      EXPECT_LE(tr[run]["tension_max"].get<double>(), robot.tension_max + 1e-12) << run;
    }
    std::printf("%s %s: LQR tensions %.3f … %.3f N, peak torque %.4f N m\n", GetParam(), plant,
                lqr["tension_min"].get<double>(), lqr["tension_max"].get<double>(),
                lqr["peak_torque"].get<double>());
  }
  // Equilibrium S(p̂) T = F at every recorded period of an LQR run, to 1e-10.
  const Recorder& rec = run_named(r, "lqr_elastic").loop->recorder();
  double worst = 0;
  for (long k = 0; k < rec.samples(); k += 7) {
    const Eigen::Vector3d p(rec.value(k, "ctrl.p_hat.x"), rec.value(k, "ctrl.p_hat.y"),
                            rec.value(k, "ctrl.p_hat.theta"));
    Eigen::Vector4d T;
    for (int i = 0; i < 4; ++i) T[i] = rec.value(k, "ctrl.T" + std::to_string(i + 1));
    const Eigen::Vector3d F(rec.value(k, "ctrl.F.x"), rec.value(k, "ctrl.F.y"), rec.value(k, "ctrl.F.M"));
    worst = std::max(worst, (structure_matrix(robot, p) * T - F).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Thesis, CableExperiments, ::testing::Values("fig7_3_circle", "fig7_4_trapezoid"));

TEST(CableTracking, IdealEncodersOnTheRigidPlantGiveTheTruePose) {
  // Forward kinematics inside the loop: with ideal encoders on the rigid (inextensible)
  // plant the measured pose is the true one, so the estimate's position follows it.
  json c = config("fig7_3_circle");
  c.erase("sensors");
  c["plants"] = {"rigid"};
  c["variants"] = json::array({json{{"label", "lqr"}, {"controller", {{"estimator", {{"type", "difference"}}}}}}});
  c["scenario"]["duration"] = 3.0;
  const ExperimentResult r = run_experiment(c, kConfig);
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const Recorder& rec = r.runs[0].loop->recorder();
  double worst = 0;
  for (long k = 0; k < rec.samples(); ++k) {
    worst = std::max({worst, std::abs(rec.value(k, "ctrl.p_hat.x") - rec.value(k, "true.x")),
                      std::abs(rec.value(k, "ctrl.p_hat.y") - rec.value(k, "true.y"))});
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(CableTracking, AnInfeasibleWrenchIsFlaggedNotHidden) {
  // 0.1 m in 50 ms needs up to 6 d / D² · m = 24 N, far beyond what 3.5 N cables at
  // 45° give (about 4 N): periods flagged infeasible.
  json c = config("fig7_3_circle");
  c["plants"] = {"rigid"};
  c["variants"] = json::array({json{{"label", "lqr"}}});
  c["scenario"]["trajectory"]["segments"] = json::array(
      {json{{"kind", "cubic"}, {"to", {0.1, 0}}, {"duration", 0.05}}, json{{"kind", "hold"}, {"duration", 0.3}}});
  c["scenario"]["duration"] = 0.5;
  const ExperimentResult r = run_experiment(c, kConfig);
  const json& tr = r.summary["tracking"]["lqr_rigid"];
  std::printf("infeasible periods: %ld of %ld\n", tr["infeasible_periods"].get<long>(), r.runs[0].result.samples);
  EXPECT_GT(tr["infeasible_periods"].get<long>(), 10);
}

TEST(CableTracking, ConfigErrorsNameTheField) {
  auto expect_error = [](json c, const std::string& field) {
    try {
      run_experiment(c, kConfig);
      FAIL() << "accepted; expected an error at " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  json c = config("fig7_3_circle");
  c.erase("variants");
  json bad = c;
  bad["controller"]["Q"] = {1, 2, 3};
  expect_error(bad, "experiment.controller.Q");
  bad = c;
  bad["plants"] = {"rigid", "floppy"};
  expect_error(bad, "experiment.plants[1]");
  bad = c;
  bad["scenario"].erase("trajectory");
  expect_error(bad, "experiment.scenario.trajectory");
  bad = c;
  bad["sensors"] = json::array({json{{"state", "phi1"}}, json{{"state", "phi2"}}, json{{"state", "phi4"}}});
  expect_error(bad, "phi3");
  bad = config("fig7_3_circle");
  bad["variants"][0]["plant_overrides"]["mass_scale"] = -1;
  expect_error(bad, "experiment.variants[0].plant_overrides.mass_scale");
  bad = c;
  bad["controller"]["discrete"] = false;  // the thesis's continuous gain: its θ pole is at −38 000 rad/s
  expect_error(bad, "experiment.controller.Q");
  bad = c;
  bad["controller"]["tension"]["method"] = "fastest";
  expect_error(bad, "experiment.controller.tension.method");
  bad = c;
  bad["robot"] = "robots/nope.json";
  expect_error(bad, "experiment.robot");
}

}  // namespace test_cable_tracking
