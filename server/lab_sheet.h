// Lab sheets (config/labs/<name>.json): a title, a Markdown text, the preset the lab
// starts from, and tasks with measurable targets that a live session checks on every
// step report it makes (status.steps, hardware/experiment/step_report.h) and, for the cable robot,
// every lap (status.laps, server/lap_watch.h) — a task is met by the first report whose
// figures and controller satisfy all its conditions:
//   {"of": "step" | "lap" | "controller", "pointer": JSON pointer into the report / the spec,
//    "min", "max" (numbers, either or both; "abs": true compares |value|) or "equals"}
// e.g. {"of": "step", "pointer": "/overshoot_percent", "max": 2},
//      {"of": "controller", "pointer": "/type", "equals": "mpc"}.
// A "step" condition is met only by a step report, a "lap" one only by a lap's
// (its "kind": "lap").
// A time figure of −1 (not reached, not settled) meets no condition; a missing value
// meets none.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace flexlab {

struct LabCondition {
  enum class Of { step, lap, controller };
  Of of = Of::step;
  std::string pointer;
  nlohmann::json equals;  // null: a range
  double min = -1e308, max = 1e308;
  bool abs = false;
};

struct LabTask {
  std::string id, text;
  std::vector<LabCondition> conditions;
};

struct LabSheet {
  std::string name, title, text, preset;
  std::vector<LabTask> tasks;
};

/// Reads and checks a sheet (std::invalid_argument naming the field under `where`).
LabSheet lab_sheet(const nlohmann::json& j, const std::string& where = "lab");
/// Loads config/labs/<name>.json (the name checked as a config name).
LabSheet load_lab_sheet(const std::string& config_dir, const std::string& name);
/// The names of the sheets in config/labs/, sorted.
std::vector<std::string> lab_names(const std::string& config_dir);
/// Whether `report` (a step report with its "controller") meets every condition of t.
bool task_met(const LabTask& t, const nlohmann::json& report);
/// {name, title, preset, text, tasks: [{id, text, conditions}]}.
nlohmann::json lab_sheet_json(const LabSheet& s);

}  // namespace flexlab
