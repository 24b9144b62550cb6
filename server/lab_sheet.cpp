#include "server/lab_sheet.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "model/config_files.h"
#include "model/json_fields.h"

namespace flexlab {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxTasks = 20, kMaxConditions = 20, kMaxText = 20000;

std::string text_field(const json& j, const char* key, const std::string& where, std::size_t max_len) {
  const std::string s = json_string(j, key, where);
  if (s.size() > max_len) json_error(where + "." + key, "longer than " + std::to_string(max_len) + " bytes");
  return s;
}

LabCondition condition(const json& c, const std::string& where) {
  if (!c.is_object()) json_error(where, "expected an object {of, pointer, min/max or equals}");
  for (const auto& [k, v] : c.items()) {
    (void)v;
    if (k != "of" && k != "pointer" && k != "min" && k != "max" && k != "abs" && k != "equals")
      json_error(where + "." + k, "unknown field (of, pointer, min, max, abs, equals)");
  }
  LabCondition out;
  const std::string of = json_string(c, "of", where);
  if (of != "step" && of != "lap" && of != "controller")
    json_error(where + ".of", "expected step, lap or controller, got " + of);
  out.of = of == "controller" ? LabCondition::Of::controller : of == "lap" ? LabCondition::Of::lap : LabCondition::Of::step;
  out.pointer = json_string(c, "pointer", where);
  try {
    (void)json::json_pointer(out.pointer);
  } catch (const json::exception&) {
    json_error(where + ".pointer", "not a JSON pointer: " + out.pointer);
  }
  if (c.contains("equals")) {
    if (c.contains("min") || c.contains("max")) json_error(where + ".equals", "either equals or min/max");
    out.equals = c["equals"];
    if (out.equals.is_null()) json_error(where + ".equals", "expected a value");
    return out;
  }
  if (!c.contains("min") && !c.contains("max")) json_error(where, "expected min, max or equals");
  if (c.contains("min")) out.min = json_number(c, "min", where, 0.0);
  if (c.contains("max")) out.max = json_number(c, "max", where, 0.0);
  if (!(out.min <= out.max)) json_error(where + ".min", "must be <= max");
  if (c.contains("abs")) {
    if (!c["abs"].is_boolean()) json_error(where + ".abs", "expected true or false");
    out.abs = c["abs"].get<bool>();
  }
  return out;
}

bool holds(const LabCondition& c, const json& v) {
  if (!c.equals.is_null()) return v == c.equals;
  if (!v.is_number()) return false;
  double x = v.get<double>();
  const std::string& p = c.pointer;
  if (x < 0 && p.size() >= 7 && p.compare(p.size() - 7, 7, "_time_s") == 0) return false;  // not reached
  if (c.abs) x = std::abs(x);
  return std::isfinite(x) && x >= c.min && x <= c.max;
}

}  // namespace

LabSheet lab_sheet(const json& j, const std::string& where) {
  if (!j.is_object()) json_error(where, "expected an object");
  for (const auto& [k, v] : j.items()) {
    (void)v;
    if (k != "name" && k != "title" && k != "text" && k != "preset" && k != "tasks")
      json_error(where + "." + k, "unknown field (name, title, text, preset, tasks)");
  }
  LabSheet s;
  s.name = text_field(j, "name", where, 64);
  s.title = text_field(j, "title", where, 200);
  s.text = text_field(j, "text", where, kMaxText);
  s.preset = text_field(j, "preset", where, 64);
  const json tasks = j.value("tasks", json());
  if (!tasks.is_array() || tasks.empty() || tasks.size() > kMaxTasks)
    json_error(where + ".tasks", "expected 1 … " + std::to_string(kMaxTasks) + " tasks");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::string w = where + ".tasks[" + std::to_string(i) + "]";
    const json& t = tasks[i];
    if (!t.is_object()) json_error(w, "expected an object {id, text, conditions}");
    LabTask task;
    task.id = text_field(t, "id", w, 64);
    if (!ids.insert(task.id).second) json_error(w + ".id", "\"" + task.id + "\" appears twice");
    task.text = text_field(t, "text", w, 1000);
    const json cs = t.value("conditions", json());
    if (!cs.is_array() || cs.empty() || cs.size() > kMaxConditions)
      json_error(w + ".conditions", "expected 1 … " + std::to_string(kMaxConditions) + " conditions");
    for (std::size_t k = 0; k < cs.size(); ++k)
      task.conditions.push_back(condition(cs[k], w + ".conditions[" + std::to_string(k) + "]"));
    s.tasks.push_back(std::move(task));
  }
  return s;
}

LabSheet load_lab_sheet(const std::string& config_dir, const std::string& name) {
  const json j = load_config(config_file(config_dir, "labs", name, "name"), "labs/" + name + ".json", "name");
  LabSheet s = lab_sheet(j, "labs/" + name + ".json");
  if (s.name != name) json_error("labs/" + name + ".json.name", "is \"" + s.name + "\", not the file's name");
  return s;
}

std::vector<std::string> lab_names(const std::string& config_dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(config_dir) / "labs", ec)) {
    if (e.path().extension() == ".json") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool task_met(const LabTask& t, const json& report) {
  const json& controller = report.contains("controller") ? report["controller"] : json();
  const bool lap = report.is_object() && report.value("kind", std::string()) == "lap";
  for (const LabCondition& c : t.conditions) {
    if ((c.of == LabCondition::Of::step && lap) || (c.of == LabCondition::Of::lap && !lap)) return false;
    const json& src = c.of == LabCondition::Of::controller ? controller : report;
    const json::json_pointer p(c.pointer);
    if (!src.is_object() || !src.contains(p) || !holds(c, src.at(p))) return false;
  }
  return true;
}

json lab_sheet_json(const LabSheet& s) {
  json tasks = json::array();
  for (const LabTask& t : s.tasks) {
    json cs = json::array();
    for (const LabCondition& c : t.conditions) {
      json o = {{"of", c.of == LabCondition::Of::controller ? "controller" : c.of == LabCondition::Of::lap ? "lap" : "step"},
                {"pointer", c.pointer}};
      if (!c.equals.is_null()) {
        o["equals"] = c.equals;
      } else {
        if (c.min > -1e308) o["min"] = c.min;
        if (c.max < 1e308) o["max"] = c.max;
        if (c.abs) o["abs"] = true;
      }
      cs.push_back(o);
    }
    tasks.push_back({{"id", t.id}, {"text", t.text}, {"conditions", cs}});
  }
  return {{"name", s.name}, {"title", s.title}, {"preset", s.preset}, {"text", s.text}, {"tasks", tasks}};
}

}  // namespace flexlab
