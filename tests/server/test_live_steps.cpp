// The step characteristics a live session reports after every reference step
// (status.steps, server/step_watch.h) against an independent run: the same step as a
// batch experiment through `flexlab run`'s report (hardware/experiment/experiment.cpp step_report,
// from the Recorder's columns rather than the watcher's buffers).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"
#include "server/live_session.h"
#include "server/live_session_helpers.h"

namespace flexlab {
namespace test_live_steps {

using nlohmann::json;
using namespace std::chrono_literals;
using session_test::options;
using session_test::run;

constexpr double kRad = std::numbers::pi / 180.0;

json live_lshape() { return json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json"); }

// Waits until status.steps holds `count` reports (at most `seconds` of wall time).
json steps_after(const LiveSession& s, std::size_t count, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    const json st = s.status();
    if (st["steps"].size() >= count) return st["steps"];
    std::this_thread::sleep_for(20ms);
  }
  ADD_FAILURE() << "fewer than " << count << " step reports after " << seconds << " s";
  return s.status()["steps"];
}

TEST(LiveSteps, A5DegreeLqrStepReportsWhatFlexlabRunReports) {
  LiveSession s("steps1", {live_lshape(), "live_lshape", ""}, options(10.0));
  std::this_thread::sleep_for(50ms);
  run(s, json{{"cmd", "set_reference"}, {"value", {95.0 * kRad}}}.dump());
  const json steps = steps_after(s, 1, 30.0);
  ASSERT_EQ(steps.size(), 1u);
  const json& live = steps[0];
  const double t_step = live["t_step_s"].get<double>();
  EXPECT_NEAR(live["duration_s"].get<double>(), 5.0 - 1e-3, 1e-9);  // the 5 s window, 5000 periods
  EXPECT_NEAR(live["step_deg"].get<double>(), 5.0, 1e-9);
  EXPECT_EQ(live["controller"]["type"], "lqr");
  EXPECT_EQ(live["index"], 1);

  // The same step in batch: the preset, the change at the live step's period (the Loop
  // applies a change at the first period with t >= its time), run to
  // the end of the live record.
  json c = live_lshape();
  c["scenario"]["duration"] = t_step + 5.0;
  c["scenario"]["reference"]["changes"] = json::array({{{"t", t_step}, {"value", {95.0 * kRad}}}});
  const ExperimentResult batch = run_experiment(c, FLEXLAB_CONFIG_DIR);
  ASSERT_TRUE(batch.ok());
  const json& b = batch.summary["step"]["nonlinear"];
  std::printf("live: rise %.5f s, overshoot %.4f %%, settling %.5f s, final %.2e deg, peak torque %.4f N.m, "
              "u25 peak %.3e m; batch: rise %.5f s, overshoot %.4f %%, settling %.5f s\n",
              live["rise_time_s"].get<double>(), live["overshoot_percent"].get<double>(),
              live["settling_time_s"].get<double>(), live["final_error_deg"].get<double>(),
              live["peak_abs_torque"].get<double>(), live["vibration"]["u25"]["peak_m_or_rad"].get<double>(),
              b["rise_time_s"].get<double>(), b["overshoot_percent"].get<double>(), b["settling_time_s"].get<double>());
  // Same plant, controller and period from the same rest: the figures agree to rounding.
  for (const char* k : {"rise_time_s", "settling_time_s", "overshoot_percent", "final_error_deg", "peak_abs_torque",
                        "peak_torque_deviation", "torque_min", "torque_max"})
    EXPECT_NEAR(live[k].get<double>(), b[k].get<double>(), 1e-9 * (1 + std::abs(b[k].get<double>()))) << k;
  for (const char* k : {"peak_m_or_rad", "decay_time_s"})
    EXPECT_NEAR(live["vibration"]["u25"][k].get<double>(), b["vibration"]["u25"][k].get<double>(), 1e-9) << k;
  // and they describe a real step: the LQR of fig3_2 rises in about a tenth of a second
  EXPECT_GT(live["rise_time_s"].get<double>(), 0.01);
  EXPECT_LT(live["rise_time_s"].get<double>(), 0.5);
  EXPECT_GT(live["settling_time_s"].get<double>(), live["rise_time_s"].get<double>());
}

TEST(LiveSteps, TheNextStepCompletesTheLastAndARampIsOneStep) {
  LiveSession s("steps2", {live_lshape(), "live_lshape", ""}, options(10.0));
  run(s, json{{"cmd", "set_reference"}, {"value", {93.0 * kRad}}}.dump());
  std::this_thread::sleep_for(100ms);  // about 1 s simulated: shorter than the 5 s window
  EXPECT_EQ(s.status()["steps"].size(), 0u);
  EXPECT_TRUE(s.status()["step_recording_since"].is_number());
  // A retune while the step runs: the step keeps the controller it started with, the
  // next one (started in the period that completes this one) is labelled with the new.
  run(s, R"({"cmd": "set_controller", "patch": {"R": 2}})");
  run(s, json{{"cmd", "set_reference"}, {"value", {90.0 * kRad}}, {"ramp", 0.5}}.dump());
  json steps = steps_after(s, 1, 10.0);
  ASSERT_GE(steps.size(), 1u);
  EXPECT_NEAR(steps[0]["step_deg"].get<double>(), 3.0, 1e-9);
  EXPECT_LT(steps[0]["duration_s"].get<double>(), 4.0);  // cut short by the ramp
  EXPECT_EQ(steps[0]["controller"]["R"], 1.0);
  // The ramp's 500 period-by-period changes are one step, to 90°.
  steps = steps_after(s, 2, 30.0);
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_NEAR(steps[1]["step_deg"].get<double>(), -3.0, 1e-9);
  EXPECT_NEAR(steps[1]["to_deg"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(steps[1]["duration_s"].get<double>(), 5.0 - 1e-3, 1e-9);
  EXPECT_EQ(steps[1]["index"], 2);
  EXPECT_EQ(steps[1]["controller"]["R"], 2.0);
  EXPECT_LT(std::abs(steps[1]["final_error_deg"].get<double>()), 0.05);
}

}  // namespace test_live_steps
}  // namespace flexlab
