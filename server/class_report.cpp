#include "server/class_report.h"

#include <cmath>
#include <sstream>

#include "server/http_reply.h"

namespace flexlab {

using nlohmann::json;

const std::vector<std::string> kClassCsvColumns = {
    "session", "preset", "kind", "index", "t_s", "controller_type", "controller", "step_deg", "rise_time_s",
    "overshoot_percent", "settling_time_s", "peak_abs_torque_Nm", "peak_torque_deviation_Nm", "u25_peak_m",
    "x_rms_m", "y_rms_m", "theta_rms_rad", "tension_min_N", "tension_max_N", "retuned", "lab", "tasks_met"};

namespace {

json last_of(const json& status, const char* key) {
  const json& a = status.value(key, json::array());
  return a.is_array() && !a.empty() ? a.back() : json(nullptr);
}

// A CSV field: as is, or quoted (with doubled quotes) when it holds a comma, quote or line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string number_at(const json& r, const json::json_pointer& p) {
  if (!r.contains(p) || !r.at(p).is_number()) return "";
  std::ostringstream o;
  o.precision(10);
  o << r.at(p).get<double>();
  return o.str();
}

}  // namespace

json class_overview(const json& statuses) {
  json out = json::array();
  for (const json& s : statuses) {
    json lab = nullptr;
    if (s.contains("lab") && s["lab"].is_object()) {
      const json& l = s["lab"];
      json tasks = json::array();
      int met = 0;
      for (const json& t : l.value("tasks", json::array())) {
        const bool m = t.value("met", false);
        met += m ? 1 : 0;
        tasks.push_back({{"id", t.value("id", "")}, {"met", m}, {"by", t.value("by", json(nullptr))}});
      }
      lab = {{"name", l.value("name", "")}, {"title", l.value("title", "")}, {"met", met},
             {"of", tasks.size()}, {"tasks", tasks}};
    }
    const std::string id = s.value("id", "");
    out.push_back({{"id", id},
                   {"preset", s.value("preset", "")},
                   {"state", s.value("state", "")},
                   {"t", s.value("t", 0.0)},
                   {"clients", s.value("clients", 0)},
                   {"controller", s.value("controller", json(nullptr))},
                   {"last_step", last_of(s, "steps")},
                   {"last_lap", last_of(s, "laps")},
                   {"steps", s.value("steps", json::array()).size()},
                   {"laps", s.value("laps", json::array()).size()},
                   {"lab", lab},
                   {"watch", "/?watch=" + id}});
  }
  return out;
}

std::string class_csv(const json& statuses) {
  std::string out;
  for (std::size_t i = 0; i < kClassCsvColumns.size(); ++i) out += (i ? "," : "") + kClassCsvColumns[i];
  out += "\n";
  for (const json& s : statuses) {
    const json lab = s.contains("lab") && s["lab"].is_object() ? s["lab"] : json(nullptr);
    for (const char* kind : {"step", "lap"}) {
      for (const json& r : s.value(kind == std::string("step") ? "steps" : "laps", json::array())) {
        std::string met;  // the lab's tasks this report met first
        if (lab.is_object()) {
          for (const json& t : lab.value("tasks", json::array())) {
            const json& by = t.value("by", json(nullptr));
            if (by.is_object() && by.value(kind, -1L) == r.value("index", -2L)) met += (met.empty() ? "" : ";") + t.value("id", std::string());
          }
        }
        const json c = r.value("controller", json(nullptr));
        using P = json::json_pointer;
        const std::vector<std::string> row = {
            s.value("id", ""), s.value("preset", ""), kind, std::to_string(r.value("index", 0L)),
            number_at(r, P(kind == std::string("step") ? "/t_step_s" : "/t_start_s")),
            c.is_object() ? c.value("type", "") : "", json_text(c),
            number_at(r, P("/step_deg")), number_at(r, P("/rise_time_s")), number_at(r, P("/overshoot_percent")),
            number_at(r, P("/settling_time_s")), number_at(r, P("/peak_abs_torque")),
            number_at(r, P("/peak_torque_deviation")), number_at(r, P("/vibration/u25/peak_m_or_rad")),
            number_at(r, P("/x/rms_error")), number_at(r, P("/y/rms_error")), number_at(r, P("/theta/rms_error")),
            number_at(r, P("/tension_min")), number_at(r, P("/tension_max")),
            r.contains("retuned") ? (r["retuned"].get<bool>() ? "true" : "false") : "",
            lab.is_object() ? lab.value("name", "") : "", met};
        for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + csv_field(row[i]);
        out += "\n";
      }
    }
  }
  return out;
}

}  // namespace flexlab
