// The instructor's view of a class (GET /api/class, GET /api/class.csv; the page
// web/instructor.html): every live session of the server with its controller, its last
// step's (or lap's) figures and its lab progress, and a CSV of every step and lap report
// the sessions keep (status.steps, status.laps: the last 20 each) — one row a report.
// Both read the sessions' status messages (SessionManager::list()), nothing else; the
// route needs the instructor token (server/access.h, `flexlab serve --instructor-token-file`).
//   overview: [{"id", "preset", "state", "t", "clients", "controller", "last_step", "last_lap",
//               "steps", "laps" (counts kept), "lab": null | {"name", "title", "met", "of",
//               "tasks": [{"id", "met", "by"}]}, "watch": "/?watch=<id>"}]
//   CSV columns: kClassCsvColumns (units in the names: SI, angles in degrees).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace flexlab {

extern const std::vector<std::string> kClassCsvColumns;

/// statuses: SessionManager::list() (an array of status messages).
nlohmann::json class_overview(const nlohmann::json& statuses);
std::string class_csv(const nlohmann::json& statuses);

}  // namespace flexlab
