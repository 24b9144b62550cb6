// HttpServer: one port, HTTP/1.1 and WebSocket (Boost.Beast over Asio), serving
// the REST API (rest_api.h) under /api/, live sessions' WebSockets
// (ws_session.h) at /ws/sessions/{id}, and the dashboard's files (static_files.h)
// elsewhere.
//
// One HttpSession per connection (http_server.cpp): read a request (headers at most
// 16 KiB, body at most body_limit bytes, else 413) → route (http_route.h: access,
// then the handler) → write → keep alive or close, or hand the socket to a WsSession
// on an upgrade; idle connections time out after idle_timeout. Cheap requests are
// answered on the I/O thread that read them; every request whose cost grows with its
// parameters, and every live command but the e-stop, runs on the ComputePool
// (compute_pool.h: niced workers, a fair share per client address, a deadline — 504
// when it passes). A client address holds at most max_connections_per_client
// connections (more get 503); when the process runs out of file descriptors the
// accept loop backs off and answers 503 from a descriptor kept in reserve. No
// exception leaves a connection handler. Off loopback an access token is required
// (generated when not given; token() tells it). docs/security.md lists every limit.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "hardware/realtime_clock.h"
#include "hardware/rig_key.h"

namespace flexlab {

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;     // 0: an ephemeral port (start() returns it)
  std::string web_root;           // the dashboard's files
  std::string config_dir;         // mechanisms/, experiments/
  std::string results_dir;        // scripted runs (run_store.h); empty: /api/runs disabled
  std::string instance;           // --instance: the prefix of the ids it creates ("a-s1f2e3", "a-run-4"); "" none
  int run_workers = 1;            // threads running scripted experiments
  int threads = 2;
  std::size_t body_limit = 1 << 20;                 // [bytes]
  std::chrono::seconds idle_timeout{30};
  std::string token;                        // "" on loopback: none; off loopback: generated if ""
  std::string instructor_token;             // GET /api/class… (server/class_report.h); "": no instructor view
  std::vector<std::string> allowed_hosts;   // Host names besides IP literals and localhost
  std::vector<std::string> allowed_origins; // extra browser origins allowed to command
  int max_sessions = 32;                    // live sessions at once
  int max_sessions_per_client = 8;          // of them, created by one client address
  std::chrono::seconds session_idle{600};   // a session with no client and no command expires
  int compute_threads = 2;                  // the ComputePool's workers (compute_pool.h)
  int compute_share = 1;                    // of them, at most this many run one client's jobs
  int compute_per_client = 8;               // one client's jobs queued or running at once (more: 429)
  std::chrono::milliseconds compute_deadline{60000};  // per compute job (then 504)
  int compute_nice = 10;                    // the workers' (and run workers') CPU priority
  int max_connections_per_client = 64;      // per client address (more: 503)
  bool ws_deflate = true;                   // permessage-deflate offered on WebSockets (ws_session.h)
  std::vector<std::string> trusted_proxies; // peers whose X-Forwarded-For names the client (access.h client_key)
  double run_max_samples = 2e6;             // a scripted run's control periods over all its runs
  double run_max_bytes = 1e9;               // a scripted run's estimated CSV bytes (run_store.h)
  double results_max_bytes = 1e10;          // the results folder (oldest finished runs deleted first)
  std::string rig_url;                      // a rig hardware sessions drive; its token is required even on loopback
  RealTimeOptions realtime{};               // a hardware session's thread (SCHED_FIFO, mlockall)
  int stale_periods = 20, rig_watchdog_periods = 20;  // a hardware session's watchdogs (network_rig.h)
  RigKey rig_key{};                         // the rig protocol's key (--key-file, hardware/rig_key.h)
  bool rig_insecure_no_key = false;         // --insecure-no-key: the all-zero key
};

class HttpServer {
 public:
  /// Checks the options (std::invalid_argument naming the field).
  explicit HttpServer(ServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds, listens and starts the threads; returns the bound port. Throws
  /// std::runtime_error if the address cannot be bound.
  unsigned short start();
  /// Stops accepting, stops sessions and runs, cancels compute jobs, closes
  /// connections, joins the threads. Idempotent. Returns false when a compute job
  /// or a run was still running after `grace` (the threads are joined anyway, later).
  bool stop(std::chrono::milliseconds grace = std::chrono::milliseconds(1500));
  /// Blocks until SIGINT or SIGTERM, then stops within 2 s: a job that does not
  /// stop by then ends with the process (std::_Exit after the results are saved).
  void run_until_signal();
  /// The access token in force ("" if none).
  const std::string& token() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexlab
