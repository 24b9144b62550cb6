// SessionManager: the server's live sessions by id ("s" + 10 random hex digits)
// — create (within a cap), find,
// list, delete — and the idle reaper: a session with no client attached and no
// command for idle_timeout is stopped and removed. Thread-safe.
//
// Create request (POST /api/sessions body; every field optional):
//   { "preset": "live_lshape",          an experiment in config/experiments/ (the default)
//     "experiment": { … },              or a whole experiment config instead
//     "run": "nonlinear",               which of its runs ("" = the first)
//     "speed": 1.0 }
// Errors name the field as body.<field> (body.preset, body.experiment.controller.R).
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "server/live_session.h"

namespace flexlab {

struct SessionManagerOptions {
  std::string config_dir;
  int max_sessions = 32;
  int max_sessions_per_client = 8;  // live sessions one client address may hold
  std::chrono::seconds idle_timeout{600};
  double telemetry_seconds = 10.0;
  std::string default_preset = "live_lshape";
  std::string rig_url;  // a rig sessions may be bound to ({"hardware": true}); "" = none
  RealTimeOptions realtime{};  // for a hardware session's thread
  int stale_periods = 20, rig_watchdog_periods = 20;
  RigKey rig_key{};              // the rig protocol's key (hardware/rig_key.h)
  bool rig_insecure_no_key = false;
  std::string instance;  // --instance: session ids "<instance>-s<hex>"
};

class SessionManager {
 public:
  explicit SessionManager(SessionManagerOptions options);
  /// Stops every session.
  ~SessionManager();

  /// Builds and starts a session from a create request of `client` (its address).
  /// Throws std::invalid_argument naming the field, std::length_error at a cap (all
  /// sessions, or this client's). `check` is called while the run is prepared (it
  /// may throw to stop: the request's deadline).
  std::shared_ptr<LiveSession> create(const nlohmann::json& request, const std::function<void()>& check = {},
                                      const std::string& client = "");
  std::shared_ptr<LiveSession> find(const std::string& id) const;
  /// Every session's status.
  nlohmann::json list() const;
  /// Stops and removes; false if there is no such session.
  bool remove(const std::string& id);
  /// Removes the sessions idle longer than the timeout now (the reaper calls it every second).
  int reap();
  std::size_t size() const;
  /// {"url": the rig's URL or null, "session": the id of the session driving it or null}.
  nlohmann::json rig() const;
  /// Stops every session (the server's shutdown); idempotent.
  void stop_all();

 private:
  void require_rig_free() const;

  SessionManagerOptions o_;
  mutable std::mutex mu_;
  bool rig_reserved_ = false;  // a hardware session is being built (mu_)
  std::map<std::string, std::shared_ptr<LiveSession>> sessions_;
  std::map<std::string, std::string> owner_;  // session id → the address that created it
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread reaper_;
};

}  // namespace flexlab
