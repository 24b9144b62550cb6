// The experiment runner's own rules: a step at t = 0 is still measured from the
// initial reference, a plant whose mesh differs from the design model is refused
// for linear and nonlinear plants alike, and variants run with their own period.
#include <gtest/gtest.h>

#include <numbers>

#include "hardware/experiment/experiment.h"

using namespace flexlab;
using nlohmann::json;

namespace test_experiment_runner {

const std::string kConfig = FLEXLAB_CONFIG_DIR;

json lqr_step(double t_step) {
  const double q0 = std::numbers::pi / 2;
  return {{"name", "t"}, {"mechanism", "mechanisms/lshape.json"}, {"q0_deg", 90}, {"plants", {"linear"}},
          {"controller", {{"type", "lqr"}, {"discrete", true},
                          {"weights", {{"u", 1e7}, {"du", 1.0}, {"q", 2e5}, {"dq", 10.0}}}, {"R", 1.0}}},
          {"scenario", {{"duration", 0.5}, {"Ts", 0.001},
                        {"reference", {{"initial", {q0}}, {"changes", {{{"t", t_step}, {"value", {q0 + 0.05}}}}}}}}},
          {"report", {{"step", {{"signal", "q"}}}}}};
}

TEST(ExperimentRunner, AStepAtTimeZeroIsMeasuredFromTheInitialReference) {
  const ExperimentResult r = run_experiment(lqr_step(0.0), kConfig);
  ASSERT_TRUE(r.ok());
  const json& s = r.summary["step"]["linear"];
  ASSERT_FALSE(s.contains("error")) << s.dump();
  EXPECT_NEAR(s["step_deg"].get<double>(), 0.05 * 180 / std::numbers::pi, 1e-9);
  EXPECT_GT(s["rise_time_s"].get<double>(), 0.0);
}

TEST(ExperimentRunner, APlantWithAnotherMeshIsRefusedForLinearPlantsToo) {
  json c = lqr_step(0.05);
  c["plant_overrides"] = {{"elements_per_beam", 3}};
  for (const char* plant : {"linear", "nonlinear"}) {
    c["plants"] = {plant};
    try {
      run_experiment(c, kConfig);
      ADD_FAILURE() << plant << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("plant_overrides"), std::string::npos) << e.what();
    }
  }
}

TEST(ExperimentRunner, VariantsRunAtTheirOwnPeriod) {
  json c = lqr_step(0.05);
  c["variants"] = {{{"label", "fast"}, {"Ts", 0.001}}, {{"label", "slow"}, {"Ts", 0.002}}};
  const ExperimentResult r = run_experiment(c, kConfig);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.runs[0].plant, "fast_linear");
  EXPECT_EQ(r.runs[0].result.samples, 500);
  EXPECT_EQ(r.runs[1].result.samples, 250);
  EXPECT_DOUBLE_EQ(r.runs[1].loop->scenario().Ts, 0.002);
}

}  // namespace test_experiment_runner
