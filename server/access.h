// Access: who may do what on this server (MISSION part F, "hostile input").
//
// Loopback without a token: every local client may do everything. With a token
// (required when the server binds any other address; generated at start and
// printed, like Jupyter, unless configured): every state-changing request
// (POST, PUT, PATCH, DELETE under /api/) and every WebSocket control connection
// must carry it, as "Authorization: Bearer <token>" or the query parameter
// token=<token>. Browsers' cross-site requests are refused: a request carrying an
// Origin header must come from the server's own origin (an allowed host at the
// server's port) or from the allowlist, and the Host header must name an allowed
// host — an IP literal, localhost, or a configured name — so a DNS-rebinding page
// cannot reach the server under its own name.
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
};

/// Hex of `bytes` bytes from std::random_device, 2 lowercase chars per byte.
std::string random_hex(int bytes);
/// 32 random bytes as 64 hex digits.
std::string generate_token();

/// The Host header (host[:port]) names an allowed host.
bool host_allowed(const AccessPolicy& p, std::string_view host_header);
/// An Origin header value is the server's own origin or in the allowlist.
/// An empty origin (no header: not a browser page) is allowed.
bool origin_allowed(const AccessPolicy& p, std::string_view origin);
/// The request carries the token (Authorization header or ?token=), or none is required.
bool token_ok(const AccessPolicy& p, std::string_view authorization, std::string_view query_token);
/// Compares secrets in time independent of where they differ.
bool secrets_equal(std::string_view a, std::string_view b);
/// The value of `key` in a request target's query ("" if absent); percent-decoded.
std::string query_value(std::string_view target, std::string_view key);

}  // namespace flexlab
