// The thesis's chapter-3 and chapter-4 experiments, run from their shipped configs
// through the same runner as `flexlab run`: every run must settle on the reference
// with every applied torque inside its bound, and the qualitative claims the thesis
// makes (Hp damps, Hc matters little, PID overshoots ≈ 35 % and vibrates more) are
// checked against what the runs measure. The figures go to docs/experiments.md.
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"

using namespace flexlab;
using nlohmann::json;

namespace test_thesis_controllers {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

ExperimentResult run(const std::string& name) {
  return run_experiment(json_load_file(kConfig + "/experiments/" + name + ".json"), kConfig);
}

void print(const std::string& name, const ExperimentResult& r) {
  for (auto it = r.summary["step"].begin(); it != r.summary["step"].end(); ++it) {
    const json& s = *it;
    std::printf("%s %-18s rise %.3f s  settle %.3f s  overshoot %5.1f %%  final %+.4f deg  tau [%.2f, %.2f]\n",
                name.c_str(), it.key().c_str(), s["rise_time_s"].get<double>(),
                s["settling_time_s"].get<double>(), s["overshoot_percent"].get<double>(),
                s["final_error_deg"].get<double>(), s["torque_min"].get<double>(),
                s["torque_max"].get<double>());
  }
}

// Every run: finished, settled within `settle` s (2 % band), final error below
// final_deg, torque in [lo, hi].
void expect_settled_within_bounds(const ExperimentResult& r, double settle, double lo, double hi,
                                  double final_deg = 0.05) {
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  for (auto it = r.summary["step"].begin(); it != r.summary["step"].end(); ++it) {
    const json& s = *it;
    SCOPED_TRACE(it.key());
    EXPECT_GT(s["settling_time_s"].get<double>(), 0.0);
    EXPECT_LT(s["settling_time_s"].get<double>(), settle);
    EXPECT_LT(std::abs(s["final_error_deg"].get<double>()), final_deg);
    EXPECT_GE(s["torque_min"].get<double>(), lo - 1e-9);
    EXPECT_LE(s["torque_max"].get<double>(), hi + 1e-9);
    if (s.contains("mpc_failed_periods")) {
      EXPECT_EQ(s["mpc_failed_periods"].get<long>(), 0);
    }
  }
}

double equilibrium_torque(const ExperimentResult& r) { return r.summary["equilibrium_torque"][0].get<double>(); }

TEST(ThesisFig3_2, LqrStepOf4DegreesSettlesUnder20Nm) {
  const ExperimentResult r = run("fig3_2_lqr_step");
  print("fig3_2", r);
  expect_settled_within_bounds(r, 0.5, -20.0, 20.0);
  for (const char* plant : {"nonlinear", "linear"}) {
    const json& s = r.summary["step"][plant];
    // The 4° step is real (the limit is approached), and the vibrations it excites die out.
    EXPECT_GT(s["peak_abs_torque"].get<double>(), 10.0);
    for (const char* u : {"u7", "u17", "u24", "u25"}) {
      const json& v = s["vibration"][u];
      EXPECT_GT(v["peak_m_or_rad"].get<double>(), 0.0) << u;
      EXPECT_LT(v["late_amplitude"].get<double>(), 0.02 * v["peak_m_or_rad"].get<double>()) << u;
    }
  }
}

TEST(ThesisFig4_3, MpcAt100HzAnd1kHzSettlesWithinTheEightNewtonMetreBand) {
  const ExperimentResult r = run("fig4_3_mpc_rate");
  print("fig4_3", r);
  const double te = equilibrium_torque(r);
  expect_settled_within_bounds(r, 1.0, te - 8, te + 8);
  // The bound is active: the step is limited by it (thesis Fig. 4.4).
  EXPECT_NEAR(r.summary["step"]["100Hz_nonlinear"]["torque_max"].get<double>(), te + 8, 1e-9);
}

TEST(ThesisFig4_5, ControlHorizonHasALimitedEffect) {
  const ExperimentResult r = run("fig4_5_mpc_hc_sweep");
  print("fig4_5", r);
  const double te = equilibrium_torque(r);
  expect_settled_within_bounds(r, 1.0, te - 8, te + 8);
  // Hc from 2 to 20: rise times within 20 % of each other.
  const double a = r.summary["step"]["Hc2_nonlinear"]["rise_time_s"], b = r.summary["step"]["Hc20_nonlinear"]["rise_time_s"];
  EXPECT_LT(std::abs(a - b), 0.2 * std::max(a, b));
}

TEST(ThesisFig4_6, LongerPredictionHorizonDampsTheResponse) {
  const ExperimentResult r = run("fig4_6_mpc_hp_sweep");
  print("fig4_6", r);
  const double te = equilibrium_torque(r);
  expect_settled_within_bounds(r, 1.5, te - 8, te + 8);
  const double os20 = r.summary["step"]["Hp20_nonlinear"]["overshoot_percent"];
  const double os160 = r.summary["step"]["Hp160_nonlinear"]["overshoot_percent"];
  EXPECT_GT(os20, 5.0);
  EXPECT_LT(os160, 0.2 * os20);
}

TEST(ThesisFig4_7, MpcToleratesLinkLengthsOffByTwentyPercent) {
  const ExperimentResult r = run("fig4_7_mpc_length");
  print("fig4_7", r);
  const double te = equilibrium_torque(r);
  // L + 20 % still creeps in at 3 s (its disturbance estimate converges slowly).
  expect_settled_within_bounds(r, 2.5, te - 8, te + 8, 0.15);
}

TEST(ThesisFig4_8, MpcToleratesYoungsModulusPlusThirtyPercent) {
  const ExperimentResult r = run("fig4_8_mpc_modulus");
  print("fig4_8", r);
  const double te = equilibrium_torque(r);
  expect_settled_within_bounds(r, 1.0, te - 8, te + 8);
  const double a = r.summary["step"]["nominal_nonlinear"]["overshoot_percent"];
  const double b = r.summary["step"]["E+30_nonlinear"]["overshoot_percent"];
  EXPECT_LT(std::abs(a - b), 2.0);  // "does not alter significantly the performance"
}

TEST(ThesisFig4_9, PidAtASimilarRiseTimeOvershootsAndVibratesMore) {
  const ExperimentResult r = run("fig4_9_mpc_vs_pid");
  print("fig4_9", r);
  ASSERT_TRUE(r.ok());
  const json& mpc = r.summary["step"]["mpc_nonlinear"];
  const json& pid = r.summary["step"]["pid_nonlinear"];
  const double te = equilibrium_torque(r);
  for (const json* s : {&mpc, &pid}) {
    EXPECT_GE((*s)["torque_min"].get<double>(), te - 8 - 1e-9);
    EXPECT_LE((*s)["torque_max"].get<double>(), te + 8 + 1e-9);
  }
  EXPECT_LT(std::abs(pid["rise_time_s"].get<double>() - mpc["rise_time_s"].get<double>()),
            0.25 * mpc["rise_time_s"].get<double>());
  EXPECT_NEAR(pid["overshoot_percent"].get<double>(), 35.0, 5.0);  // thesis: ≈ 35 %
  EXPECT_LT(mpc["overshoot_percent"].get<double>(), 0.5 * pid["overshoot_percent"].get<double>());
  EXPECT_GT(pid["vibration"]["u12"]["late_amplitude"].get<double>(),
            3 * mpc["vibration"]["u12"]["late_amplitude"].get<double>());
  // The same gains at 1 kHz with the flexible modes shaped (tests/hardware/test_pid_shaping.cpp):
  // they settle, near the thesis's overshoot, inside the band (its vibration: test_pid_shaping).
  const json& shaped = r.summary["step"]["pid_shaped_nonlinear"];
  EXPECT_GT(shaped["settling_time_s"].get<double>(), 0.0);
  EXPECT_LT(shaped["settling_time_s"].get<double>(), 2.0);
  EXPECT_NEAR(shaped["overshoot_percent"].get<double>(), 30.0, 10.0);
  EXPECT_GE(shaped["torque_min"].get<double>(), te - 8 - 1e-9);
  EXPECT_LE(shaped["torque_max"].get<double>(), te + 8 + 1e-9);
}

}  // namespace test_thesis_controllers
