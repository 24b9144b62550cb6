// Lab sheets (server/lab_sheet.h): every shipped sheet loads and names a preset; a bad
// sheet is refused naming the field; a live session ticks each task of lqr_weights with
// a design known to meet it, and not with one known to miss it (the figures of the
// step reports, hardware/step_report.h).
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
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using testing::options;
using testing::run;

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

json wait_steps(const LiveSession& s, std::size_t n) {
  for (int i = 0; i < 300; ++i) {
    const json st = s.status();
    if (st["steps"].size() >= n) return st;
    std::this_thread::sleep_for(20ms);
  }
  ADD_FAILURE() << "fewer than " << n << " steps";
  return s.status();
}

TEST(LabSheets, LqrWeightsTicksEachTaskWithAKnownGoodDesignAndNotWithABadOne) {
  const SessionSource src{json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json"),
                          "live_lshape", ""};
  LiveSession s("lab1", src, options(10.0));
  std::this_thread::sleep_for(300ms);  // 3 s: the arm's sag from the undeformed start has settled
  run(s, R"({"cmd": "lab", "name": "lqr_weights"})");
  EXPECT_EQ(s.status()["lab"]["name"], "lqr_weights");
  const double deg = std::numbers::pi / 180;
  // Step 1, the preset's stiff LQR (Q on q 2e5): fast, but at the torque limit and
  // bending the tip 2.7 mm.
  run(s, json{{"cmd", "set_reference"}, {"value", {95 * deg}}}.dump());
  json st = wait_steps(s, 1);
  // Step 2, Q on q 2e4: gentler and quieter, no longer within 0.3 s.
  run(s, R"({"cmd": "set_controller", "patch": {"weights": {"q": 20000}}})");
  run(s, json{{"cmd", "set_reference"}, {"value", {90 * deg}}}.dump());
  st = wait_steps(s, 2);
  const json& steps = st["steps"];
  std::printf("step 1: settling %.3f s, overshoot %.2f %%, torque dev %.2f N.m, u25 %.3f mm; step 2: %.3f s, %.2f %%, "
              "%.2f N.m, %.3f mm\n",
              steps[0]["settling_time_s"].get<double>(), steps[0]["overshoot_percent"].get<double>(),
              steps[0]["peak_torque_deviation"].get<double>(),
              steps[0]["vibration"]["u25"]["peak_m_or_rad"].get<double>() * 1e3, steps[1]["settling_time_s"].get<double>(),
              steps[1]["overshoot_percent"].get<double>(), steps[1]["peak_torque_deviation"].get<double>(),
              steps[1]["vibration"]["u25"]["peak_m_or_rad"].get<double>() * 1e3);
  const json& tasks = st["lab"]["tasks"];
  ASSERT_EQ(tasks.size(), 3u);
  const LabSheet sheet = load_lab_sheet(FLEXLAB_CONFIG_DIR, "lqr_weights");
  const auto by = [&](const char* id) {
    for (const json& t : tasks)
      if (t["id"] == id) return t;
    return json();
  };
  // fast: met by the stiff design (step 1), not by the soft one
  EXPECT_TRUE(by("fast")["met"].get<bool>());
  EXPECT_EQ(by("fast")["by"]["step"], 1);
  EXPECT_FALSE(task_met(sheet.tasks[0], steps[1]));
  // gentle and quiet_tip: met by the soft design (step 2), not by the stiff one
  for (const char* id : {"gentle", "quiet_tip"}) {
    EXPECT_TRUE(by(id)["met"].get<bool>()) << id;
    EXPECT_EQ(by(id)["by"]["step"], 2) << id;
    EXPECT_EQ(by(id)["by"]["controller"]["weights"]["q"], 20000) << id;
  }
  EXPECT_FALSE(task_met(sheet.tasks[1], steps[0]));
  EXPECT_FALSE(task_met(sheet.tasks[2], steps[0]));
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

}  // namespace
}  // namespace flexlab
