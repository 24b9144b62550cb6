// HttpServer: one port, HTTP/1.1 (Boost.Beast over Asio), serving the REST API
// (rest_api.h) under /api/ and the dashboard's files (static_files.h) elsewhere.
// WebSocket sessions join here with the live-session work.
//
// One HttpSession per connection (http_server.cpp): read a request (body at most
// body_limit bytes, else 413) → answer → write → keep alive or close; idle
// connections time out after idle_timeout. Handlers run on the server's thread pool;
// a failing handler answers 500 and the server goes on. Binding is loopback-only
// until the access-token work lands: any other host is refused at start.
#pragma once

#include <chrono>
#include <memory>
#include <string>

namespace flexlab {

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;     // 0: an ephemeral port (start() returns it)
  std::string web_root;           // the dashboard's files
  std::string config_dir;         // mechanisms/, experiments/
  std::string results_dir;        // scripted runs (run_store.h); empty: /api/runs disabled
  int run_workers = 1;            // threads running scripted experiments
  int threads = 2;
  std::size_t body_limit = 1 << 20;                 // [bytes]
  std::chrono::seconds idle_timeout{30};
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
  /// Stops accepting, closes connections, joins the threads. Idempotent.
  void stop();
  /// Blocks until SIGINT or SIGTERM, then stops.
  void run_until_signal();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexlab
