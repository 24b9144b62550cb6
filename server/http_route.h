// HTTP routing: one parsed request → what the server does with it, as plain
// functions of the request (Boost.Beast's parsed message), so every step is tested
// and fuzzed without a socket (tests/fuzz/fuzz_http_request.cpp).
//
//   check_access   Host, Origin and token (access.h): 403 / 401, or go on
//   request_lane   io (cheap and bounded: health, status, lists, immediate commands, files)
//                  or compute (its cost grows with its parameters: ComputePool)
//   route_request  the reply: REST (rest_api.h) under /api/, else a static file
//   check_upgrade  a WebSocket upgrade's path, access, Sec-WebSocket-Key/Version and
//                  control key → the session and role, or the refusal
// No function here lets an exception out: any failure is a reply (500 at worst), and
// every reply is valid JSON whatever bytes the request held.
#pragma once

#include <boost/beast/http.hpp>
#include <memory>
#include <optional>
#include <string>

#include "server/access.h"
#include "server/http_reply.h"

namespace flexlab {

class CancelToken;
class LiveSession;
class RunStore;
class SweepStore;
class SessionManager;

using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;

/// The longest request target routed (path and query) [bytes]; longer is 414.
inline constexpr std::size_t kMaxTargetBytes = 4096;

/// What routing needs of the server.
struct RouteContext {
  const AccessPolicy* policy = nullptr;
  std::string config_dir, web_root;
  RunStore* runs = nullptr;
  SessionManager* sessions = nullptr;
  const CancelToken* cancel = nullptr;  // the compute job's token (null on an I/O thread)
  std::string client;                   // the peer's address
  SweepStore* sweeps = nullptr;         // posted sweeps (null: /api/sweeps answers 503)
};

/// The access checks before any handler: 403 for a foreign Host or Origin, 401
/// without the token where it is needed (`control`: a state-changing API request or
/// a WebSocket control connection; `query_token`: ?token= accepted, WebSocket only).
std::optional<HttpReply> check_access(const HttpRequest& req, const AccessPolicy& policy, bool control,
                                      bool query_token);

enum class Lane { io, compute };
/// Where a request runs: on the I/O thread that read it, or on the compute pool.
Lane request_lane(const HttpRequest& req);

/// The reply to a (non-upgrade) request, access checked first.
HttpReply route_request(const HttpRequest& req, const RouteContext& ctx);

/// A WebSocket upgrade that may proceed: the session and whether it may command.
struct UpgradeGrant {
  std::shared_ptr<LiveSession> session;
  bool control = false;
  int protocol = 2;  // the protocol version the connection speaks (?protocol=, server/protocol.h)
};
/// GET /ws/sessions/{id}[?control=<key>][&token=<token>][&protocol=2|3]: exactly one well-formed
/// Sec-WebSocket-Key (base64 of 16 bytes) and Sec-WebSocket-Version 13, access,
/// an existing session and, for control, its key. The refusal otherwise.
struct UpgradeCheck {
  std::optional<UpgradeGrant> grant;
  HttpReply refusal;
};
UpgradeCheck check_upgrade(const HttpRequest& req, const RouteContext& ctx);

}  // namespace flexlab
