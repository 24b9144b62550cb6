// WsSession: one WebSocket connection to a live session (Boost.Beast), speaking
// docs/protocol.md. Every async step is a member below:
//   accept(upgrade request) → on_accept: hello, layout (text); status comes with the first frame
//   read → on_read: a JSON command → parsed here, run on the compute pool
//          (compute_pool.h, this client address's share; LiveSession::execute), its
//          ack or error queued as text; the e-stop, display and the other immediate
//          commands (session_command.h) run here at once when none is waiting
//   tick (timer at the client's display rate) → a frame is due
//   subscribe (protocol 3 connections, watchers too): the columns and value type of this
//          client's frames, checked against the run's layout and answered at once; kept by
//          name across runs (a subscription message after each new layout)
//   pump: one write at a time — queued text first, then a frame built now from the
//          latest state (latest wins) and every telemetry row since this client's
//          cursor (complete, up to the ring's window; beyond it a "lag" message)
// Commands of one connection run in order, one at a time (at most max_pending_commands
// wait; more are refused). No exception leaves a handler: a failure closes this
// connection only. When
// the session ends (deleted, expired, server stopping) the client gets a last
// status ("stopped") and a close. Nothing here blocks the session's thread or
// another connection: a client that stops reading only stops its own frames (its
// cursor falls behind; idle connections are pinged and closed by the stream's timeout).
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http.hpp>
#include <memory>
#include <string>

#include "server/telemetry_ring.h"

namespace flexlab {

class ComputePool;
class LiveSession;

struct WsOptions {
  bool control = false;          // this client may command the session
  double display_rate = 30.0;    // [Hz], until the client's "display" command
  double command_rate = 50.0;    // commands per second (token bucket) …
  int command_burst = 100;       // … and its burst
  std::size_t max_frame_rows = kTelemetryChunkRows;  // one ring read per frame
  std::size_t max_queued_texts = 256;  // acks/errors/status waiting; more closes the connection
  std::size_t max_pending_commands = 16;  // commands waiting for the one running; more are refused
  int protocol = 2;              // the version this connection speaks (server/protocol.h)
  bool deflate = true;           // permessage-deflate, if the client offers it
};

/// Takes over the socket of an HTTP connection whose request is a WebSocket upgrade.
/// client: the peer's address (its compute share); slot: held while the connection lives.
void start_ws_session(boost::asio::ip::tcp::socket&& socket,
                      boost::beast::http::request<boost::beast::http::string_body> upgrade,
                      std::shared_ptr<LiveSession> session, WsOptions options, ComputePool& compute,
                      std::string client, std::shared_ptr<void> slot);

}  // namespace flexlab
