// The OpenAPI document (server/openapi.cpp) against the router (handle_api): every
// documented path answers its documented methods (not 404 "path", not 405), other
// methods there answer 405, and paths the document does not name answer 404 "path"
// — so the document cannot drift from the code. The paths and methods come from
// the document itself; only the undocumented probes are listed here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <set>
#include <string>
#include <vector>

#include "server/live_session.h"
#include "server/rest_api.h"
#include "server/session_manager.h"

using namespace flexlab;
using nlohmann::json;

namespace test_openapi_routes {

const std::vector<std::string> kMethods = {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE"};

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

// A request target for a documented path: {name} → lshape, {id} → id.
std::string concrete(std::string path, const std::string& id) {
  for (const auto& [param, value] : {std::pair<std::string, std::string>{"{name}", "lshape"}, {"{id}", id}}) {
    for (auto p = path.find(param); p != std::string::npos; p = path.find(param)) path.replace(p, param.size(), value);
  }
  EXPECT_EQ(path.find('{'), std::string::npos) << "a path parameter this test does not know: " << path;
  return path;
}

std::string field(const HttpReply& r) {
  const json j = json::parse(r.body, nullptr, false);
  return j.is_object() ? j.value("field", "") : "";
}

bool no_route(const HttpReply& r) { return r.status == 404 && field(r) == "path"; }

struct Operation {
  std::string path, method;  // method upper case
};

std::vector<Operation> documented_operations() {
  const json doc = openapi_document();
  std::vector<Operation> ops;
  for (const auto& [path, item] : doc.at("paths").items()) {
    for (const auto& [method, op] : item.items()) ops.push_back({path, upper(method)});
  }
  return ops;
}

bool documented(const std::vector<Operation>& ops, const std::string& path, const std::string& method) {
  for (const Operation& o : ops) {
    // HEAD is answered wherever GET is (rest_api.cpp), without being listed.
    if (o.path == path && (o.method == method || (method == "HEAD" && o.method == "GET"))) return true;
  }
  return false;
}

// Harmless bodies: nothing is created where a manager is present.
std::string body_for(const std::string& path, const std::string& method) {
  if (method != "POST") return "";
  if (path == "/api/sessions") return R"({"unknown_field": 1})";  // 400 before anything is built
  if (path == "/api/sessions/{id}/commands") return R"({"cmd": "pause"})";
  return "{}";
}

TEST(OpenApiRoutes, DocumentsOnlyApiPaths) {
  const json doc = openapi_document();
  ASSERT_TRUE(doc.at("paths").is_object());
  EXPECT_FALSE(doc["paths"].empty());
  const std::set<std::string> http_methods = {"get", "head", "post", "put", "patch", "delete", "options", "trace"};
  for (const auto& [path, item] : doc["paths"].items()) {
    EXPECT_EQ(path.rfind("/api/", 0), 0u) << path;
    for (const auto& [method, op] : item.items()) {
      EXPECT_TRUE(http_methods.count(method)) << path << " " << method;
      EXPECT_TRUE(op.contains("responses")) << path << " " << method;
    }
  }
  // The security schemes the operations refer to exist.
  for (const Operation& o : documented_operations()) {
    std::string key = o.method;
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    const json& op = doc["paths"][o.path][key];
    if (!op.contains("security")) continue;
    for (const json& alternative : op["security"]) {
      for (const auto& [scheme, scopes] : alternative.items()) {
        EXPECT_TRUE(doc["components"]["securitySchemes"].contains(scheme)) << o.path << " " << scheme;
      }
    }
  }
}

// No run store and no session manager: /api/runs… and /api/sessions… answer 503,
// which is a route too; everything else answers as on a server.
TEST(OpenApiRoutes, EveryDocumentedOperationIsARouteAndNothingElseIs) {
  const ApiContext ctx{FLEXLAB_CONFIG_DIR};
  const std::vector<Operation> ops = documented_operations();
  std::set<std::string> paths;
  for (const Operation& o : ops) paths.insert(o.path);
  for (const std::string& path : paths) {
    for (const std::string& method : kMethods) {
      const HttpReply r = handle_api(method, concrete(path, "s1"), body_for(path, method), ctx);
      const std::string what = method + " " + path + " → " + std::to_string(r.status) + " " + r.body;
      EXPECT_FALSE(no_route(r)) << what;
      if (documented(ops, path, method)) {
        EXPECT_NE(r.status, 405u) << what;
      } else if (r.status != 503) {
        EXPECT_EQ(r.status, 405u) << "undocumented method answered: " << what;
      }
    }
  }
  // Paths the document does not name are not routes.
  for (const char* path : {"/api", "/api/", "/api/nope", "/api/healthz", "/api/health/x", "/api/version/",
                           "/api/openapi", "/api/mechanisms/lshape/scene", "/api/mechanisms/", "/api/linearize/x",
                           "/api/modes/x", "/api/sessionsX", "/api/runsX", "/api/experimentsX", "/api/presets",
                           "/ws/sessions/s1"}) {
    for (const char* method : {"GET", "POST"}) {
      const HttpReply r = handle_api(method, path, "", ctx);
      EXPECT_TRUE(no_route(r)) << method << " " << path << " → " << r.status << " " << r.body;
    }
  }
}

// With a session manager (and no session yet) the sessions routes dispatch on the
// path before they look up the id: documented ones answer 404 "id", others 404 "path".
TEST(OpenApiRoutes, SessionRoutesMatchTheDocumentExactly) {
  SessionManagerOptions so;
  so.config_dir = FLEXLAB_CONFIG_DIR;
  SessionManager sessions(so);
  ApiContext ctx{FLEXLAB_CONFIG_DIR};
  ctx.sessions = &sessions;
  const std::vector<Operation> ops = documented_operations();
  for (const Operation& o : ops) {
    if (o.path.rfind("/api/sessions", 0) != 0) continue;
    const HttpReply r = handle_api(o.method, concrete(o.path, "s404"), body_for(o.path, o.method), ctx);
    const std::string what = o.method + " " + o.path + " → " + std::to_string(r.status) + " " + r.body;
    if (o.path == "/api/sessions") {
      EXPECT_EQ(r.status, o.method == "POST" ? 400u : 200u) << what;
    } else {
      EXPECT_EQ(r.status, 404u) << what;
      EXPECT_EQ(field(r), "id") << what;
    }
  }
  EXPECT_EQ(handle_api("PUT", "/api/sessions", "", ctx).status, 405u);
  for (const char* path : {"/api/sessions/s1/bogus", "/api/sessions/s1/commands/x", "/api/sessions/s1/telemetry/",
                           "/api/sessions/s1/", "/api/sessions/", "/api/sessions/a/b", "/api/sessions/a.b",
                           "/api/sessions/s1/scene", "/api/sessions/s1/layout"}) {
    const HttpReply r = handle_api("GET", path, "", ctx);
    EXPECT_TRUE(no_route(r)) << path << " → " << r.status << " " << r.body;
  }
  EXPECT_EQ(sessions.size(), 0u);
}

// One live session: its routes take exactly the documented methods (the control
// key given, so 403 cannot hide a 405); DELETE last, as it removes the session.
TEST(OpenApiRoutes, SessionMethodsMatchTheDocument) {
  SessionManagerOptions so;
  so.config_dir = FLEXLAB_CONFIG_DIR;
  SessionManager sessions(so);
  const std::shared_ptr<LiveSession> s = sessions.create(json::object());
  ApiContext ctx{FLEXLAB_CONFIG_DIR};
  ctx.sessions = &sessions;
  ctx.control_key = s->control_key();
  const std::vector<Operation> ops = documented_operations();
  const std::vector<std::string> paths = {"/api/sessions/{id}/telemetry", "/api/sessions/{id}/commands",
                                          "/api/sessions/{id}"};
  for (const bool deleting : {false, true}) {
    for (const std::string& path : paths) {
      for (const std::string& method : kMethods) {
        if ((method == "DELETE") != deleting) continue;
        const HttpReply r = handle_api(method, concrete(path, s->id()), body_for(path, method), ctx);
        const std::string what = method + " " + path + " → " + std::to_string(r.status) + " " + r.body.substr(0, 300);
        if (documented(ops, path, method)) {
          EXPECT_EQ(r.status, 200u) << what;
        } else {
          EXPECT_EQ(r.status, 405u) << what;
        }
      }
    }
  }
  EXPECT_EQ(sessions.size(), 0u) << "DELETE /api/sessions/{id} is documented and removes the session";
}

}  // namespace test_openapi_routes
