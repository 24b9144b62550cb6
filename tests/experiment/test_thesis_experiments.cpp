// The thesis's chapter-2 experiments, run from their shipped configs through the
// same runner as `flexlab run`: Fig. 2.4/2.5 (nonlinear vs linearized impulse
// response) and Fig. 2.6/2.7 (Kalman observer measuring q and u19).
#include <gtest/gtest.h>

#include <cstdio>

#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"

using namespace flexlab;

namespace test_thesis_experiments {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

ExperimentResult run(const std::string& name) {
  return run_experiment(json_load_file(kConfig + "/experiments/" + name + ".json"), kConfig);
}

const nlohmann::json& at_time(const nlohmann::json& rows, double t) {
  for (const auto& r : rows) {
    if (std::abs(r["t"].get<double>() - t) < 1e-9) return r;
  }
  throw std::out_of_range("no row at t = " + std::to_string(t));
}

TEST(ThesisFig2_4, LinearAndNonlinearImpulseResponsesAgreeAtPoint4Seconds) {
  const ExperimentResult r = run("fig2_4_impulse");
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  const auto& q = r.summary["compare"]["q"];
  const auto& at04 = at_time(q["at"], 0.4);
  const double pct = at04["percent_of_value"].get<double>();
  std::printf("Fig. 2.4: q error at 0.4 s = %.3e rad = %.5f %% of q (thesis: about 0.06 %%)\n",
              at04["abs_error"].get<double>(), pct);
  const auto& u11 = at_time(r.summary["compare"]["u11"]["at"], 0.4);
  std::printf("Fig. 2.5: u11 (node 2's θ_y) error at 0.4 s = %.3e rad (%.3f %% of its peak deviation)\n",
              u11["abs_error"].get<double>(), u11["percent_of_peak_deviation"].get<double>());
  EXPECT_LT(pct, 0.2);
  // The mechanism really left the equilibrium (the inverted arm falls over),
  // and the two models drift apart as it does: the comparison is not vacuous.
  EXPECT_GT(q["peak_deviation"].get<double>(), 0.05);
  EXPECT_GT(at04["abs_error"].get<double>(), at_time(q["at"], 0.1)["abs_error"].get<double>());
}

TEST(ThesisFig2_4, TheExponentialPlantReproducesItAsTightCvodeDoes) {
  // The linear–nonlinear difference of q at 0.4 s (the thesis's figure) is 2.5e-6 of q:
  // within 1 % of itself needs q to 4e-8 rad after the inverted arm has fallen for 0.35 s.
  // The reference is CVODE at rtol 1e-12 (it and the exponential plant at 31 µs steps
  // agree to 5e-5 of the difference; at rtol 1e-10 CVODE is still 0.4 % off). The
  // experiment's own solver (exponential, 125 µs steps) must be within 1 %; the default
  // 1 ms step and CVODE at the config's tolerances are printed: both are several % off.
  nlohmann::json c = json_load_file(kConfig + "/experiments/fig2_4_impulse.json");
  const auto diff_at = [&](const nlohmann::json& solver) {
    nlohmann::json e = c;
    e["solver"] = solver;
    const ExperimentResult r = run_experiment(e, kConfig);
    EXPECT_TRUE(r.ok()) << solver.dump();
    return at_time(r.summary["compare"]["q"]["at"], 0.4)["abs_error"].get<double>();
  };
  const double tight = diff_at({{"method", "cvode"}, {"rtol", 1e-12}, {"atol_position", 1e-14}, {"atol_velocity", 1e-11}});
  nlohmann::json own = c["solver"];
  ASSERT_EQ(own.value("method", "auto"), "auto");  // the exponential plant: the L-shape's default
  const double expo = diff_at(own);
  const double expo_1ms = diff_at({{"method", "exponential"}});
  own["method"] = "cvode";
  const double cvode = diff_at(own);
  const auto apart = [&](double v) { return 100 * std::abs(v - tight) / tight; };
  std::printf("Fig. 2.4: q linear–nonlinear at 0.4 s: CVODE rtol 1e-12 %.6e; the experiment's solver %.6e (%.3f %% apart); "
              "exponential at 1 ms %.6e (%.3f %%); CVODE at the config's tolerances %.6e (%.3f %%)\n",
              tight, expo, apart(expo), expo_1ms, apart(expo_1ms), cvode, apart(cvode));
  EXPECT_LT(apart(expo), 1.0);
}

TEST(ThesisFig2_6, KalmanObserverConvergesWithinPoint2Seconds) {
  const ExperimentResult r = run("fig2_6_observer");
  ASSERT_TRUE(r.ok()) << r.summary.dump(1);
  for (const char* run : {"thesis_nonlinear", "thesis_1khz_nonlinear", "discrete_nonlinear", "discrete_1khz_nonlinear"}) {
    const auto& obs = r.summary["observer"][run];
    for (const char* s : {"q", "u19"}) {
      std::printf("Fig. 2.6/2.7 %s: %s estimate within 1 %% of the response peak from t = %.4f s on (to 0.4 s); "
                  "largest error from 0.1 s to the end %.3f %% of the peak %.3e\n",
                  run, s, obs[s]["settle_time"].get<double>(), obs[s]["max_percent_of_peak_from"].get<double>(),
                  obs[s]["peak_response"].get<double>());
    }
    // The observer started 0.5° off: it had something to converge from.
    EXPECT_GT(obs["q"]["max_error"].get<double>(), 0.008) << run;
  }
  // The thesis's continuous observer at 10 kHz: q below 1 % of its peak before 0.2 s,
  // u19 below 1 % at 0.2 s — but it does not stay there: fed held measurements, it lags
  // u19's 163 rad/s vibration (docs/model.md); at 1 kHz by far more. Bound what it does.
  const auto& thesis = r.summary["observer"]["thesis_nonlinear"];
  EXPECT_GE(thesis["q"]["settle_time"].get<double>(), 0.0);
  EXPECT_LE(thesis["q"]["settle_time"].get<double>(), 0.2);
  EXPECT_LT(at_time(thesis["u19"]["at"], 0.2)["percent_of_peak"].get<double>(), 1.0);
  EXPECT_GT(thesis["u19"]["max_percent_of_peak_from"].get<double>(), 1.0);
  EXPECT_GT(r.summary["observer"]["thesis_1khz_nonlinear"]["u19"]["max_percent_of_peak_from"].get<double>(), 10.0);
  // The discrete (ZOH-exact) Kalman filter at the loop rate on the minimal modal model:
  // u19 (and q) within 1 % of the peak at every sample from 0.1 s to the end, at 1 and
  // 10 kHz (issue: the observer of Figs. 2.6/2.7).
  for (const char* run : {"discrete_nonlinear", "discrete_1khz_nonlinear"}) {
    const auto& obs = r.summary["observer"][run];
    for (const char* s : {"q", "u19"}) {
      EXPECT_LT(obs[s]["max_percent_of_peak_from"].get<double>(), 1.0) << run << " " << s;
      EXPECT_GE(obs[s]["settle_time"].get<double>(), 0.0) << run << " " << s;
      EXPECT_LE(obs[s]["settle_time"].get<double>(), 0.1) << run << " " << s;
    }
    // The impulse really moved u19: the bound is against a response, not a still tip.
    EXPECT_GT(obs["u19"]["peak_response"].get<double>(), 5e-4) << run;
  }
}

TEST(Experiments, BadConfigNamesTheField) {
  auto c = json_load_file(kConfig + "/experiments/fig2_4_impulse.json");
  c["scenario"]["torque_pulses"][0]["duration"] = -0.01;
  try {
    run_experiment(c, kConfig);
    FAIL() << "accepted a negative pulse duration";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("experiment.scenario.torque_pulses[0].duration"),
              std::string::npos) << e.what();
  }
  c = json_load_file(kConfig + "/experiments/fig2_4_impulse.json");
  c["plants"] = {"nonlinear", "quantum"};
  EXPECT_THROW(run_experiment(c, kConfig), std::invalid_argument);
  c = json_load_file(kConfig + "/experiments/fig2_4_impulse.json");
  c["scenario"]["load_pulses"] = {{{"t_start", 0.1}, {"duration", 0.1}, {"node", 9}, {"force", {0, 1, 0}}}};
  const ExperimentResult r = run_experiment(c, kConfig);
  // A force on a node that does not exist stops the run with the field named.
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.runs[0].result.error.find("node"), std::string::npos) << r.runs[0].result.error;
}

}  // namespace test_thesis_experiments
