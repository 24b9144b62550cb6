// Access: who may do what on this server (MISSION part F, "hostile input").
//
// Loopback without a token: every local client may do everything. With a token
// (required when the server binds any other address; generated at start and
// printed, like Jupyter, unless configured): every state-changing request
// (POST, PUT, PATCH, DELETE under /api/) must carry it as "Authorization: Bearer
// <token>", and every WebSocket control connection as that header or the query
// parameter token=<token> (browsers cannot set headers on a WebSocket).
// Browsers' cross-site requests are refused: a request carrying an Origin header
// must come from the server's own origin — http://<the host and port the client
// reached it by: its Host header>, or for a loopback server any loopback name
// (localhost, 127.0.0.1, [::1]) at the server's port — or from the allowlist
// (--allow-origin). An IP literal in an Origin is no better than a name: a page
// served from any other address may not drive the server. The Host header must name
// an allowed host — an IP literal, localhost, or a configured name (without case or a
// final dot) — so a DNS-rebinding page cannot reach the server under its own name.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace flexlab {

struct AccessPolicy {
  std::string token;                         // empty: none required
  std::vector<std::string> allowed_hosts;    // besides IP literals and localhost
  std::vector<std::string> allowed_origins;  // full origins, "http://lab.example:8080"
  unsigned short port = 0;                   // the server's port
  bool loopback = true;                      // the server binds a loopback address
  std::vector<std::string> trusted_proxies;  // peers whose X-Forwarded-For names the client
  std::string instructor_token;              // the instructor view's (GET /api/class…); empty: no such view
};

/// Hex of `bytes` bytes from std::random_device, 2 lowercase chars per byte.
std::string random_hex(int bytes);
/// 32 random bytes as 64 hex digits.
std::string generate_token();

/// The Host header (host[:port]) names an allowed host.
bool host_allowed(const AccessPolicy& p, std::string_view host_header);
/// An Origin header value is the server's own origin — the origin of `host_header`
/// (the Host the request was sent to, if an allowed host), or a loopback name at the
/// server's port for a loopback server — or in the allowlist. An empty origin (no header: not a browser
/// page) is allowed; "null" and every other origin are not.
bool origin_allowed(const AccessPolicy& p, std::string_view origin, std::string_view host_header);
/// The request carries the token (Authorization header, or query_token where the
/// caller accepts one), or none is required.
bool token_ok(const AccessPolicy& p, std::string_view authorization, std::string_view query_token);
/// The request carries the instructor token as "Authorization: Bearer <token>" (false
/// when the server has none).
bool instructor_ok(const AccessPolicy& p, std::string_view authorization);
/// The address a request counts against (its client's share of connections, sessions
/// and compute): the peer's address, or — when the peer is one of `trusted_proxies` (a
/// TLS proxy in front) — the last address of its X-Forwarded-For (the one the proxy
/// saw; a malformed one counts as the proxy). IPv6 addresses count by their /64 (one
/// host's prefix), IPv4-mapped ones as IPv4.
std::string client_key(std::string_view peer, std::string_view forwarded_for,
                       const std::vector<std::string>& trusted_proxies);
/// Compares secrets in time independent of where they differ.
bool secrets_equal(std::string_view a, std::string_view b);
/// The value of `key` in a request target's query ("" if absent); percent-decoded.
std::string query_value(std::string_view target, std::string_view key);

}  // namespace flexlab
