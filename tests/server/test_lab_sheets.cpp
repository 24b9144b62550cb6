// Lab sheets (server/lab_sheet.h): every shipped sheet loads and names a preset; a bad
// sheet is refused naming the field; a live session ticks each task of lqr_weights and
// of pid_vibration with a design known to meet it, and not with one known to miss it
// (the figures of the step reports, hardware/experiment/step_report.h).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <thread>

#include "model/json_fields.h"
#include "server/lab_sheet.h"
#include "server/live_session.h"
#include "server/live_session_helpers.h"

namespace flexlab {
namespace test_lab_sheets {

using nlohmann::json;
using namespace std::chrono_literals;
using session_test::options;
using session_test::run;

TEST(LabSheets, EveryShippedSheetLoadsAndStartsFromAPreset) {
  const std::vector<std::string> names = lab_names(FLEXLAB_CONFIG_DIR);
  ASSERT_FALSE(names.empty());
  for (const std::string& n : names) {
    const LabSheet s = load_lab_sheet(FLEXLAB_CONFIG_DIR, n);
    EXPECT_FALSE(s.tasks.empty()) << n;
    EXPECT_TRUE(std::filesystem::exists(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/" + s.preset + ".json"))
        << n << ": preset " << s.preset;
  }
}

TEST(LabSheets, ABadSheetIsRefusedNamingTheField) {
  const json good = json::parse(R"({"name": "x", "title": "t", "text": "m", "preset": "live_lshape",
    "tasks": [{"id": "a", "text": "t", "conditions": [{"of": "step", "pointer": "/overshoot_percent", "max": 2}]}]})");
  EXPECT_NO_THROW(lab_sheet(good));
  const auto refused = [&](const char* patch, const char* field) {
    json j = good;
    j.merge_patch(json::parse(patch));
    try {
      lab_sheet(j);
      ADD_FAILURE() << patch << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << patch << ": " << e.what();
    }
  };
  refused(R"({"extra": 1})", "lab.extra");
  refused(R"({"tasks": []})", "lab.tasks");
  refused(R"({"tasks": [{"id": "a", "text": "t", "conditions": [{"of": "plant", "pointer": "/x", "max": 1}]}]})",
          "lab.tasks[0].conditions[0].of");
  refused(R"({"tasks": [{"id": "a", "text": "t", "conditions": [{"of": "step", "pointer": "x", "max": 1}]}]})",
          "lab.tasks[0].conditions[0].pointer");
  refused(R"({"tasks": [{"id": "a", "text": "t", "conditions": [{"of": "step", "pointer": "/x", "min": 2, "max": 1}]}]})",
          "lab.tasks[0].conditions[0].min");
  refused(R"({"tasks": [{"id": "a", "text": "t", "conditions": [{"of": "step", "pointer": "/x"}]}]})",
          "lab.tasks[0].conditions[0]");
  json twice = good;
  twice["tasks"].push_back(good["tasks"][0]);
  try {
    lab_sheet(twice);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lab.tasks[1].id"), std::string::npos) << e.what();
  }
}

TEST(LabSheets, ConditionsReadTheReportAndTheController) {
  const LabSheet s = lab_sheet(json::parse(R"({"name": "x", "title": "t", "text": "m", "preset": "p", "tasks": [
    {"id": "a", "text": "t", "conditions": [{"of": "step", "pointer": "/settling_time_s", "max": 0.5},
                                           {"of": "step", "pointer": "/step_deg", "min": 4.9, "abs": true},
                                           {"of": "controller", "pointer": "/type", "equals": "lqr"}]}]})"));
  const LabTask& t = s.tasks[0];
  json r = {{"settling_time_s", 0.3}, {"step_deg", -5.0}, {"controller", {{"type", "lqr"}}}};
  EXPECT_TRUE(task_met(t, r));
  r["settling_time_s"] = -1;  // not settled: meets no time condition
  EXPECT_FALSE(task_met(t, r));
  r["settling_time_s"] = 0.3;
  r["controller"]["type"] = "pid";
  EXPECT_FALSE(task_met(t, r));
  r["controller"]["type"] = "lqr";
  r["step_deg"] = 3.0;
  EXPECT_FALSE(task_met(t, r));
  r.erase("step_deg");  // missing: not met
  EXPECT_FALSE(task_met(t, r));
}

// The session's status once status[key] ("steps" or "laps") holds n reports.
json wait_reports(const LiveSession& s, const char* key, std::size_t n) {
  for (int i = 0; i < 1000; ++i) {
    const json st = s.status();
    if (st[key].size() >= n) return st;
    std::this_thread::sleep_for(20ms);
  }
  ADD_FAILURE() << "fewer than " << n << " " << key;
  return s.status();
}
json wait_steps(const LiveSession& s, std::size_t n) { return wait_reports(s, "steps", n); }
json wait_laps(const LiveSession& s, std::size_t n) { return wait_reports(s, "laps", n); }

TEST(LabSheets, LqrWeightsTicksEachTaskWithAKnownGoodDesignAndNotWithABadOne) {
  const SessionSource src{json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json"),
                          "live_lshape", ""};
  LiveSession s("lab1", src, options(10.0));
  std::this_thread::sleep_for(300ms);  // 3 s: the arm's sag from the undeformed start has settled
  run(s, R"({"cmd": "lab", "name": "lqr_weights"})");
  EXPECT_EQ(s.status()["lab"]["name"], "lqr_weights");
  const double deg = std::numbers::pi / 180;
  // Step 1, the preset's stiff LQR (Q on q 2e5): fast, but at the torque limit and
  // bending the tip 2.7 mm. Step 2, Q on q 2e3: gentle, slow. Step 3, Q on q 2e4: the
  // tip quiet and settled within 0.6 s. (Each retune 0.5 s before its step: a step in
  // the very period of a switch is softened by the bumpless blend, control/bumpless.h.)
  run(s, json{{"cmd", "set_reference"}, {"value", {95 * deg}}}.dump());
  json st = wait_steps(s, 1);
  double ref = 95;
  for (int q : {2000, 20000}) {
    run(s, json{{"cmd", "set_controller"}, {"patch", {{"weights", {{"q", q}}}}}}.dump());
    std::this_thread::sleep_for(50ms);
    ref = ref == 95 ? 90 : 95;
    run(s, json{{"cmd", "set_reference"}, {"value", {ref * deg}}}.dump());
    st = wait_steps(s, q == 2000 ? 2 : 3);
  }
  const json& steps = st["steps"];
  for (const json& x : steps)
    std::printf("step %d (Q on q %g): settling %.3f s, overshoot %.2f %%, torque dev %.2f N.m, u25 %.3f mm\n",
                x["index"].get<int>(), x["controller"]["weights"]["q"].get<double>(), x["settling_time_s"].get<double>(),
                x["overshoot_percent"].get<double>(), x["peak_torque_deviation"].get<double>(),
                x["vibration"]["u25"]["peak_m_or_rad"].get<double>() * 1e3);
  const json& tasks = st["lab"]["tasks"];
  ASSERT_EQ(tasks.size(), 3u);
  ASSERT_EQ(steps.size(), 3u);
  const LabSheet sheet = load_lab_sheet(FLEXLAB_CONFIG_DIR, "lqr_weights");
  // task i is met by step i + 1 (its known-good design), and by none of the other two
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(tasks[i]["id"], sheet.tasks[i].id);
    EXPECT_TRUE(tasks[i]["met"].get<bool>()) << sheet.tasks[i].id;
    EXPECT_EQ(tasks[i]["by"]["step"], static_cast<int>(i) + 1) << sheet.tasks[i].id;
    for (std::size_t k = 0; k < 3; ++k) {
      if (k != i) {
        EXPECT_FALSE(task_met(sheet.tasks[i], steps[k])) << sheet.tasks[i].id << " by step " << k + 1;
      }
    }
  }
  EXPECT_EQ(tasks[1]["by"]["controller"]["weights"]["q"], 2000);
  // detached: no lab; an unknown sheet is refused naming the field
  run(s, R"({"cmd": "lab", "name": null})");
  EXPECT_TRUE(s.status()["lab"].is_null());
  try {
    run(s, R"({"cmd": "lab", "name": "no_such_lab"})");
    ADD_FAILURE();
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "name") << e.detail;
  }
}

TEST(LabSheets, PidVibrationTicksEachTaskWithAKnownGoodDesignAndNotWithABadOne) {
  const SessionSource src{json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape_pid.json"),
                          "live_lshape_pid", ""};
  LiveSession s("lab2", src, options(10.0));
  std::this_thread::sleep_for(300ms);
  run(s, R"({"cmd": "lab", "name": "pid_vibration"})");
  const double deg = std::numbers::pi / 180;
  // Step 1: the preset's thesis PID (Tf 50 ms): the 26 Hz mode grows, it never settles.
  // Step 2: the controller form's default (Tf 1 ms, roll-off 700 rad/s): settles, slowly.
  // Step 3: kp 150, ki 400, kd 15: quick (batch: 0.99 s, 24 %), the tip bent 3.3 mm.
  // Step 4: kp 60, ki 100, kd 10: the tip bent 1.4 mm, settled in 1.5 s.
  const json shaped = {{"type", "pid"}, {"measurement", "q"}, {"kp", 39}, {"ki", 25}, {"kd", 3.5}, {"tf", 0.001},
                       {"bias", "equilibrium"}, {"torque_limit", 20},
                       {"filters", {{{"type", "low_pass"}, {"omega", 700}, {"zeta", 0.5}},
                                    {{"type", "low_pass"}, {"omega", 700}, {"zeta", 0.5}}}}};
  run(s, json{{"cmd", "set_reference"}, {"value", {95 * deg}}}.dump());
  json st = wait_steps(s, 1);
  double ref = 95;
  std::size_t n = 1;
  for (const json& gains : {json::object(), json{{"kp", 150}, {"ki", 400}, {"kd", 15}}, json{{"kp", 60}, {"ki", 100}, {"kd", 10}}}) {
    json spec = shaped;
    spec.merge_patch(gains);
    run(s, json{{"cmd", "set_controller"}, {"spec", spec}}.dump());
    std::this_thread::sleep_for(300ms);  // 3 s: the thesis PID's vibration, or the last step's tail, damped
    ref = ref == 95 ? 90 : 95;
    run(s, json{{"cmd", "set_reference"}, {"value", {ref * deg}}}.dump());
    st = wait_steps(s, ++n);
  }
  const json& steps = st["steps"];
  for (const json& x : steps)
    std::printf("step %d (kp %g, tf %g): settling %.3f s, overshoot %.2f %%, |tau| %.2f N.m, u25 %.3f mm, late %.2e m\n",
                x["index"].get<int>(), x["controller"]["kp"].get<double>(), x["controller"]["tf"].get<double>(),
                x["settling_time_s"].get<double>(), x["overshoot_percent"].get<double>(), x["peak_abs_torque"].get<double>(),
                x["vibration"]["u25"]["peak_m_or_rad"].get<double>() * 1e3,
                x["vibration"]["u25"]["late_amplitude"].get<double>());
  ASSERT_EQ(steps.size(), 4u);
  const LabSheet sheet = load_lab_sheet(FLEXLAB_CONFIG_DIR, "pid_vibration");
  ASSERT_EQ(sheet.tasks.size(), 3u);
  // which steps meet which task: the thesis PID none; settle: 2, 3, 4; quick: 3; gentle_tip: 4
  const std::vector<std::vector<bool>> expected = {{false, true, true, true}, {false, false, true, false},
                                                   {false, false, false, true}};
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_EQ(task_met(sheet.tasks[i], steps[k]), expected[i][k]) << sheet.tasks[i].id << " by step " << k + 1;
  }
  const json& tasks = st["lab"]["tasks"];
  EXPECT_EQ(tasks[0]["by"]["step"], 2);
  EXPECT_EQ(tasks[1]["by"]["step"], 3);
  EXPECT_EQ(tasks[2]["by"]["step"], 4);
}

TEST(LabSheets, MpcHorizonsTicksEachTaskWithAKnownGoodDesignAndNotWithABadOne) {
  const SessionSource src{json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape_mpc.json"),
                          "live_lshape_mpc", ""};
  LiveSession s("lab3", src, options(10.0));
  std::this_thread::sleep_for(300ms);
  run(s, R"({"cmd": "lab", "name": "mpc_horizons"})");
  const double deg = std::numbers::pi / 180;
  // Step 1: the preset (Hp 200, Hc 20): 3.5 % but Hp > 180 and 7.3 N·m. Step 2: Hp 100:
  // quick (0.40 s, 12 %). Step 3: Hp 180: 4.6 %. Step 4 (down): Hp 500, Hc 3: 3.0 %, 2.25 N·m, 0.87 s.
  run(s, json{{"cmd", "set_reference"}, {"value", {95 * deg}}}.dump());
  json st = wait_steps(s, 1);
  double ref = 95;
  std::size_t n = 1;
  for (const json& patch : {json{{"Hp", 100}}, json{{"Hp", 180}}, json{{"Hp", 500}, {"Hc", 3}}}) {
    run(s, json{{"cmd", "set_controller"}, {"patch", patch}}.dump());
    std::this_thread::sleep_for(300ms);  // 3 s: the last step's tail has settled under the new design
    ref = ref == 95 ? 90 : 95;
    run(s, json{{"cmd", "set_reference"}, {"value", {ref * deg}}}.dump());
    st = wait_steps(s, ++n);
  }
  const json& steps = st["steps"];
  for (const json& x : steps)
    std::printf("step %d (Hp %d, Hc %d): settling %.3f s, overshoot %.2f %%, torque dev %.2f N.m\n", x["index"].get<int>(),
                x["controller"]["Hp"].get<int>(), x["controller"]["Hc"].get<int>(), x["settling_time_s"].get<double>(),
                x["overshoot_percent"].get<double>(), x["peak_torque_deviation"].get<double>());
  ASSERT_EQ(steps.size(), 4u);
  const LabSheet sheet = load_lab_sheet(FLEXLAB_CONFIG_DIR, "mpc_horizons");
  ASSERT_EQ(sheet.tasks.size(), 3u);
  // task i is met by step i + 2 (its known-good design) and by no other step
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(task_met(sheet.tasks[i], steps[k]), k == i + 1) << sheet.tasks[i].id << " by step " << k + 1;
    }
    EXPECT_EQ(st["lab"]["tasks"][i]["by"]["step"], static_cast<int>(i) + 2) << sheet.tasks[i].id;
  }
}

TEST(LabSheets, CableTrackingTicksEachTaskWithAKnownGoodDesignAndNotWithABadOne) {
  const SessionSource src{json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_feriba3.json"),
                          "live_feriba3", ""};
  LiveSession s("lab4", src, options(10.0));
  run(s, R"({"cmd": "lab", "name": "cable_tracking"})");
  // Lap 1: the preset's LQR (batch: x 9.6 µm, y 7.2 µm, T_min 0.5 N). During lap 2 the
  // weights go 10× lighter (lap 2 retuned), lap 3 runs them (10.7 µm); during lap 4 the
  // tension method becomes max_margin, lap 5 runs it (T >= 1.6 N, 29 µm).
  json st = wait_laps(s, 1);
  run(s, R"({"cmd": "set_controller", "patch": {"Q": [2.5e5, 2.5e5, 180, 160, 160, 0.3]}})");
  st = wait_laps(s, 3);
  run(s, R"({"cmd": "set_controller", "patch": {"tension": {"method": "max_margin"}}})");
  st = wait_laps(s, 5);
  const json& laps = st["laps"];
  for (const json& x : laps)
    std::printf("lap %d (%s Q on x %g, %s): x %.2f um, y %.2f um, T %.3f ... %.3f N%s\n", x["index"].get<int>(),
                x["controller"]["type"].get<std::string>().c_str(), x["controller"]["Q"][0].get<double>(),
                x["controller"]["tension"]["method"].get<std::string>().c_str(), x["x"]["rms_error"].get<double>() * 1e6,
                x["y"]["rms_error"].get<double>() * 1e6, x["tension_min"].get<double>(), x["tension_max"].get<double>(),
                x["retuned"].get<bool>() ? " (retuned)" : "");
  ASSERT_EQ(laps.size(), 5u);
  EXPECT_TRUE(laps[1]["retuned"].get<bool>());
  EXPECT_TRUE(laps[3]["retuned"].get<bool>());
  const LabSheet sheet = load_lab_sheet(FLEXLAB_CONFIG_DIR, "cable_tracking");
  ASSERT_EQ(sheet.tasks.size(), 3u);
  // track: laps 1 and 3; light: lap 3; taut: lap 5 (retuned laps: none)
  const std::vector<std::vector<bool>> expected = {{true, false, true, false, false}, {false, false, true, false, false},
                                                   {false, false, false, false, true}};
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_EQ(task_met(sheet.tasks[i], laps[k]), expected[i][k]) << sheet.tasks[i].id << " by lap " << k + 1;
    }
  }
  const json& tasks = st["lab"]["tasks"];
  EXPECT_EQ(tasks[0]["by"]["lap"], 1);
  EXPECT_EQ(tasks[1]["by"]["lap"], 3);
  EXPECT_EQ(tasks[2]["by"]["lap"], 5);
  // a step task is never met by a lap, nor a lap task by a step
  LabTask step_task{"s", "", {LabCondition{LabCondition::Of::step, "/x/rms_error", nullptr, -1e308, 1.0, false}}};
  EXPECT_FALSE(task_met(step_task, laps[0]));
  json step = laps[0];
  step.erase("kind");
  EXPECT_FALSE(task_met(sheet.tasks[0], step));
}

}  // namespace test_lab_sheets
}  // namespace flexlab
