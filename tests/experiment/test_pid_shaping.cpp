// The PID with its flexible modes shaped (config/experiments/pid_shaped_step.json, the
// fig4_9 variant pid_shaped, the dashboard's default): its discrete closed loop with
// the plant's own linear model — each of the ±20 % E and L plants, linearised at the
// experiment's angle, zero-order hold at 1 kHz — has every pole inside the unit circle,
// where the thesis's PID (50 ms derivative filter) has the 163 rad/s mode outside it;
// and on the nonlinear plants the 5° step settles (2 % band) within 10 s with the tip
// vibration gone, where the thesis's PID never settles.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>

#include "control/discretize.h"
#include "control/frequency_response.h"
#include "control/loop_analysis.h"
#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"
#include "model/linearize.h"

using namespace flexlab;
using nlohmann::json;

namespace test_pid_shaping {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

json experiment(const std::string& name) { return json_load_file(kConfig + "/experiments/" + name + ".json"); }

// The closed loop of run `label`: its controller's law on its plant's mechanism
// linearised at q0 (τ → the rig's measurements).
LoopAnalysis loop_of(const json& config, const std::string& label) {
  RunOptions o;
  o.only_run = label;
  const auto prepared = prepare_experiment(config, kConfig, o);
  const PreparedRun r = prepared_run(*prepared, 0);
  const Mechanism plant = load_mechanism(kConfig + "/" + config["mechanism"].get<std::string>(), r.plant_overrides);
  const LinearModel lm = linearize(plant, r.q0);
  const int ny = static_cast<int>(r.design.measured_states.size());
  StateSpace P;
  P.A = lm.F;
  P.B = lm.G.col(0);
  P.C = Eigen::MatrixXd::Zero(ny, lm.F.rows());
  for (int i = 0; i < ny; ++i) P.C(i, r.design.measured_states[static_cast<std::size_t>(i)]) = 1;
  P.D = Eigen::MatrixXd::Zero(ny, 1);
  const double Ts = r.design.Ts;
  const auto law = design_controller(r.controller_spec, r.design)->linear_law(Ts, ny);
  EXPECT_TRUE(law.has_value()) << label;
  const Eigen::VectorXd w = with_resonances(logspace(-1, std::log10(0.999 * M_PI / Ts), 400), {&P});
  return analyse_loop(c2d_zoh(P, Ts), *law, w);
}

double largest_pole(const LoopAnalysis& a) { return a.poles.cwiseAbs().maxCoeff(); }

TEST(PidShaping, TheShapedPidHoldsEveryPlantOfTheFamilyAndTheThesissDoesNot) {
  const json step = experiment("pid_shaped_step");  // at 90°, full state measured
  for (const char* label : {"shaped_nonlinear", "shaped_E-20_nonlinear", "shaped_E+20_nonlinear",
                            "shaped_L-20_nonlinear", "shaped_L+20_nonlinear"}) {
    const LoopAnalysis a = loop_of(step, label);
    std::printf("%-24s largest |z| %.9f  PM %.1f deg at %.1f rad/s\n", label, largest_pole(a), a.phase_margin_deg,
                a.gain_crossover);
    EXPECT_EQ(a.unstable, 0) << label << ": largest |z| " << largest_pole(a);
  }
  const LoopAnalysis thesis = loop_of(step, "thesis_1khz_nonlinear");
  EXPECT_GT(thesis.unstable, 0);
  // The thesis's setting (fig4_9: 0 deg, q and u12 measured): the 1 kHz variant too.
  const json fig = experiment("fig4_9_mpc_vs_pid");
  EXPECT_EQ(loop_of(fig, "pid_shaped_nonlinear").unstable, 0);
  EXPECT_GT(loop_of(fig, "pid_nonlinear").unstable, 0);  // 100 Hz, the 50 ms filter
}

TEST(PidShaping, AFiveDegreeStepSettlesOnEveryPlantOfTheFamily) {
  const ExperimentResult r = run_experiment(experiment("pid_shaped_step"), kConfig);
  ASSERT_TRUE(r.ok());
  for (auto it = r.summary["step"].begin(); it != r.summary["step"].end(); ++it) {
    const json& s = *it;
    const double settle = s["settling_time_s"].get<double>();
    const double late = s["vibration"]["u25"]["late_amplitude"].get<double>();
    std::printf("pid_shaped_step %-24s rise %.3f s  settle %6.3f s  overshoot %5.1f %%  |tau| %.2f  late u25 %.2e m\n",
                it.key().c_str(), s["rise_time_s"].get<double>(), settle, s["overshoot_percent"].get<double>(),
                s["peak_abs_torque"].get<double>(), late);
    SCOPED_TRACE(it.key());
    if (it.key().rfind("shaped", 0) == 0) {
      EXPECT_GT(settle, 0.0);
      EXPECT_LT(settle, 10.0);
      EXPECT_LT(late, 1e-5);  // 10 µm
      EXPECT_LT(std::abs(s["final_error_deg"].get<double>()), 0.01);
    } else {
      EXPECT_LT(settle, 0.0);  // never within 2 % (-1)
      EXPECT_GT(late, 1e-3);
    }
  }
}

}  // namespace test_pid_shaping
