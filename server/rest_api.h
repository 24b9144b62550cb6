// REST API: stateless requests about mechanisms and their linear models, as plain
// functions of (method, target, body) → HttpReply, described by the OpenAPI 3
// document at /api/openapi.json (server/openapi.cpp).
//
//   GET /api/health                       {"status": "ok"}
//   GET /api/version                      {"name", "version", "protocol"}
//   GET /api/mechanisms                   [{"name", "description", "joints", "states"}]
//   GET /api/mechanisms/{name}            the mechanism's config and its state labels
//   GET /api/experiments                  the presets: [{"name", "title", "runs"}]
//   GET /api/linearize?mechanism=lshape&q=90[&outputs=q,u19][&format=json|csv]
//   GET /api/modes?mechanism=lshape&q=0[&count=10][&format=json|csv]
//   POST /api/runs                        an experiment JSON → 202 {"id", "state"} (run_store.h)
//   GET  /api/runs                        every run's id, state, name
//   GET  /api/runs/{id}[?format=csv&run=<label>]   status and summary, or one run's CSV
//   POST /api/sweeps                      a sweep manifest → 202 {"id", "state"} (sweep_store.h)
//   GET  /api/sweeps[/{id}[?format=csv|json]]      every sweep; one's status, or its table
//   POST   /api/sessions                  {preset | experiment, run, speed} → 201 {"id", "control_key", "ws", "watch"}
//   GET    /api/sessions                  every live session's status
//   GET    /api/sessions/{id}             its status and telemetry layout
//   POST   /api/sessions/{id}/commands    one command (docs/protocol.md) → {"type": "ack", …}
//   GET    /api/sessions/{id}/telemetry[?format=csv]   the telemetry window kept (JSON or CSV)
//   DELETE /api/sessions/{id}             stops it
//   GET    /api/class, /api/class.csv     the instructor view (server/class_report.h; the instructor token)
//   Commands and DELETE need the session's control key: header X-Control-Key or ?control=.
// Angles q in degrees (one per joint, comma-separated); results in SI units.
// Errors: 400 {"error", "field", "detail"} naming the query parameter, 404 for an
// unknown route or mechanism, 405 for a wrong method. Sessions and scripted runs
// join here with the live server.
#pragma once

#include <string>

#include "server/http_reply.h"

namespace flexlab {

class CancelToken;
class RunStore;
class SessionManager;
class SweepStore;

struct ApiContext {
  std::string config_dir;              // holds mechanisms/ and experiments/
  RunStore* runs = nullptr;            // scripted runs; null: /api/runs answers 503
  SessionManager* sessions = nullptr;  // live sessions; null: /api/sessions answers 503
  SweepStore* sweeps = nullptr;        // posted sweeps; null: /api/sweeps answers 503
  std::string control_key{};           // the request's X-Control-Key header (or ?control=)
  const CancelToken* cancel = nullptr; // the compute job's deadline (null: none)
  std::string client{};                // the client's address (its share of sessions)
  bool instructor_view = false;        // the server has an instructor token (GET /api/class…)
  bool instructor = false;             // the request carries it (Authorization: Bearer)
};

/// Request bodies: JSON nested at most this deep.
inline constexpr int kMaxJsonDepth = 64;
/// Telemetry exports (GET /api/sessions/{id}/telemetry) built or being written at once.
inline constexpr int kMaxTelemetryExports = 4;

/// Cost caps of the computing routes (docs/security.md; named in the OpenAPI document).
/// A frequency response costs about 22 µs per output and frequency point here, a μ
/// point about 1 ms: each cap keeps its route near a second on this 2-core machine.
inline constexpr std::size_t kMaxOutputs = 32;       // outputs of /api/bode, /api/linearize
inline constexpr long kMaxResponsePoints = 20000;    // outputs × points of /api/bode, /api/hankel
inline constexpr std::size_t kMaxFamilyScales = 5;   // E and rho factors each of /api/family (25 members)
inline constexpr long kMaxFamilyPoints = 40000;      // members × outputs × points of /api/family
inline constexpr int kMaxRobustPoints = 1000;        // frequency points of /api/robust

inline constexpr const char* kFlexlabVersion = FLEXLAB_VERSION;  // the CMake project's VERSION

/// target: the request target, path and query ("/api/modes?mechanism=lshape&q=0").
HttpReply handle_api(const std::string& method, const std::string& target, const std::string& body,
                     const ApiContext& ctx);

/// The OpenAPI 3 description of the API.
nlohmann::json openapi_document();

}  // namespace flexlab
