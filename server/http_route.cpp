#include "server/http_route.h"

#include <regex>

#include "server/compute_pool.h"
#include "server/live_session.h"
#include "server/protocol.h"
#include "server/rest_api.h"
#include "server/session_manager.h"
#include "server/static_files.h"

namespace flexlab {

namespace http = boost::beast::http;
using nlohmann::json;

namespace {

bool state_changing(http::verb v) { return v != http::verb::get && v != http::verb::head && v != http::verb::options; }

std::string_view field_of(const HttpRequest& req, http::field f) {
  const auto it = req.find(f);
  return it == req.end() ? std::string_view{} : std::string_view(it->value().data(), it->value().size());
}

std::string path_of(const HttpRequest& req) {
  const std::string_view t(req.target().data(), req.target().size());
  return std::string(t.substr(0, t.find('?')));
}

// The body is an immediate session command (session_command.h: the e-stop, a
// reference, a load, a flag), read with a depth limit: it runs on the I/O thread, so
// it must stay cheap whatever the body holds (the caller takes only short bodies).
bool immediate_body(const std::string& body) {
  struct TooDeep {};
  try {
    const json j = json::parse(body, [](int depth, json::parse_event_t, json&) {
      if (depth > 4) throw TooDeep{};
      return true;
    });
    const auto c = j.is_object() ? j.find("cmd") : j.end();
    if (!j.is_object() || c == j.end() || !c->is_string()) return false;
    const std::string& name = c->get_ref<const std::string&>();
    for (const char* slow : {"set_controller", "set_plant", "preset", "reset"}) {
      if (name == slow) return false;
    }
    return true;  // (an unknown command is refused by the parser at once)
  } catch (...) {
    return false;
  }
}

// A Sec-WebSocket-Key is the base64 of 16 bytes: 22 digits, the last of them with
// its low 4 bits zero (A, Q, g, w), then "==" (RFC 6455 §4.1, §11.3.1).
bool websocket_key_ok(std::string_view k) {
  if (k.size() != 24 || k.substr(22) != "==") return false;
  for (std::size_t i = 0; i < 22; ++i) {
    const char c = k[i];
    const bool b64 = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '/';
    if (!b64) return false;
  }
  const char last = k[21];
  return last == 'A' || last == 'Q' || last == 'g' || last == 'w';
}

}  // namespace

std::optional<HttpReply> check_access(const HttpRequest& req, const AccessPolicy& policy, bool control,
                                      bool query_token) {
  // One Host: a proxy that reads the last of two would route what we checked the first of.
  if (req.count(http::field::host) > 1) return error_reply(400, "bad request", "Host", "more than one Host header");
  const auto host = req.find(http::field::host);
  const std::string_view host_value = field_of(req, http::field::host);
  if (host != req.end() && !host_allowed(policy, host_value)) {
    return error_reply(403, "forbidden", "Host", "this server answers only to its own host names");
  }
  const std::string_view origin = field_of(req, http::field::origin);
  if ((control || state_changing(req.method())) && !origin_allowed(policy, origin, host_value)) {
    return error_reply(403, "forbidden", "Origin",
                       "cross-origin requests may not change state: " + std::string(origin.substr(0, 200)));
  }
  if (control) {
    const std::string target(req.target());
    if (!token_ok(policy, field_of(req, http::field::authorization), query_token ? query_value(target, "token") : "")) {
      return error_reply(401, "unauthorized", "token",
                         query_token ? "this server needs its access token (Authorization: Bearer … or ?token=)"
                                     : "this server needs its access token (Authorization: Bearer …)");
    }
  }
  return std::nullopt;
}

Lane request_lane(const HttpRequest& req) {
  if (req.target().size() > kMaxTargetBytes) return Lane::io;  // 414 at once
  const std::string path = path_of(req);
  if (path.rfind("/api/", 0) != 0) return Lane::io;  // files (and /api itself: 404)
  static const std::regex io_routes(
      "/api/(health|version|openapi\\.json|rig|experiments|runs|runs/[^/]+|sessions|sessions/[^/]+|sessions/[^/]+/"
      "estop)");
  static const std::regex commands("/api/sessions/[^/]+/commands");
  const bool post = req.method() == http::verb::post;
  if (std::regex_match(path, io_routes)) {
    // Preparing an experiment designs its controllers: POST /api/runs and /api/sessions compute.
    return post && (path == "/api/runs" || path == "/api/sessions" || path == "/api/sweeps") ? Lane::compute : Lane::io;
  }
  // The e-stop always wins: over /commands too, it never waits in a queue; nor do the
  // other immediate commands (a reference, a load, a flag).
  if (post && req.body().size() <= 1024 && std::regex_match(path, commands) && immediate_body(req.body())) {
    return Lane::io;
  }
  return Lane::compute;
}

// A target too long to route (std::regex recurses per character of what it matches).
std::optional<HttpReply> too_long(const HttpRequest& req) {
  if (req.target().size() <= kMaxTargetBytes) return std::nullopt;
  return error_reply(414, "URI too long", "path", "the request target is over " + std::to_string(kMaxTargetBytes) + " bytes");
}

HttpReply route_request(const HttpRequest& req, const RouteContext& ctx) {
  if (auto r = too_long(req)) return *r;
  try {
    const std::string target(req.target());
    const std::string method(req.method_string());
    const std::string path = path_of(req);
    const bool api = path.rfind("/api/", 0) == 0 || path == "/api";
    // An e-stop needs no token: stopping a rig must never wait for credentials (Host
    // and Origin are still checked, so no foreign page can send it).
    static const std::regex estop_route("/api/sessions/[A-Za-z0-9_-]{1,64}/estop");
    const bool estop = std::regex_match(path, estop_route);
    if (auto denied = check_access(req, *ctx.policy, api && state_changing(req.method()) && !estop, false)) {
      return *denied;
    }
    if (api) {
      ApiContext a{ctx.config_dir, ctx.runs, ctx.sessions, ctx.sweeps, "", ctx.cancel, ctx.client};
      const auto key = req.find("X-Control-Key");
      a.control_key = key != req.end() ? std::string(key->value()) : query_value(target, "control");
      const auto auth = req.find(http::field::authorization);
      a.instructor_view = !ctx.policy->instructor_token.empty();
      a.instructor = instructor_ok(*ctx.policy, auth != req.end() ? std::string_view(auth->value().data(), auth->value().size())
                                                                  : std::string_view());
      return handle_api(method, target, req.body(), a);
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return error_reply(405, "method not allowed", "method", method + ": files are read with GET");
    }
    return serve_static(ctx.web_root, path);
  } catch (const Cancelled& e) {
    return error_reply(504, "deadline exceeded", "", e.what());
  } catch (const std::exception& e) {
    return error_reply(500, "internal error", "", e.what());
  } catch (...) {
    return error_reply(500, "internal error", "", "unknown exception");
  }
}

UpgradeCheck check_upgrade(const HttpRequest& req, const RouteContext& ctx) {
  UpgradeCheck out;
  if (auto r = too_long(req)) {
    out.refusal = *r;
    return out;
  }
  try {
    static const std::regex ws_route("/ws/sessions/([A-Za-z0-9_-]{1,64})");
    const std::string target(req.target());
    const std::string path = path_of(req);
    std::smatch m;
    if (!std::regex_match(path, m, ws_route)) {
      out.refusal = error_reply(404, "not found", "path", path.substr(0, 200));
      return out;
    }
    if (req.count(http::field::sec_websocket_key) != 1 || !websocket_key_ok(field_of(req, http::field::sec_websocket_key))) {
      out.refusal = error_reply(400, "bad request", "Sec-WebSocket-Key", "expected one key: the base64 of 16 bytes");
      return out;
    }
    if (req.count(http::field::sec_websocket_version) != 1 || field_of(req, http::field::sec_websocket_version) != "13") {
      out.refusal = error_reply(400, "bad request", "Sec-WebSocket-Version", "expected 13");
      out.refusal.headers.push_back({"Sec-WebSocket-Version", "13"});
      return out;
    }
    const std::string key = query_value(target, "control");
    const std::string version = query_value(target, "protocol");
    int protocol = kProtocolDefault;
    if (!version.empty()) {
      if (version.size() != 1 || version[0] < '0' + kProtocolOldest || version[0] > '0' + kProtocolVersion) {
        out.refusal = error_reply(400, "bad request", "protocol",
                                  "expected " + std::to_string(kProtocolOldest) + " … " + std::to_string(kProtocolVersion) +
                                      " (the protocol version this client speaks)");
        return out;
      }
      protocol = version[0] - '0';
    }
    // Even a watcher's upgrade from a browser page must come from our own origin.
    const std::string_view origin = field_of(req, http::field::origin);
    if (auto denied = check_access(req, *ctx.policy, !key.empty(), true)) {
      out.refusal = *denied;
      return out;
    }
    if (!origin_allowed(*ctx.policy, origin, field_of(req, http::field::host))) {
      out.refusal = error_reply(403, "forbidden", "Origin", "cross-origin WebSocket: " + std::string(origin.substr(0, 200)));
      return out;
    }
    const auto session = ctx.sessions ? ctx.sessions->find(m[1].str()) : nullptr;
    if (!session) {
      out.refusal = error_reply(404, "not found", "id", "no live session " + m[1].str());
      return out;
    }
    if (!key.empty() && !secrets_equal(key, session->control_key())) {
      out.refusal = error_reply(403, "forbidden", "control", "the control key does not match");
      return out;
    }
    out.grant = UpgradeGrant{session, !key.empty(), protocol};
  } catch (const std::exception& e) {
    out.grant.reset();
    out.refusal = error_reply(500, "internal error", "", e.what());
  }
  return out;
}

}  // namespace flexlab
