// Hardening item 2: a page served from any IP address could drive a loopback server
// (POST /api/sessions with Origin: http://203.0.113.5:8080 got 201, a control upgrade
// from http://10.0.0.1:8080 got 101): origin_allowed reused the Host rule "an IP
// literal cannot be rebound". An Origin is allowed only when it is the server's own
// origin — the host and port the client reached it by, loopback names for a loopback
// server — or listed with --allow-origin.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/access.h"
#include "server_process.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

TEST(SecurityOrigins, AnIpLiteralOriginIsNotTheServersOwn) {
  ServerProcess srv({});
  const unsigned short port = srv.port();
  const std::string p = std::to_string(port);
  const std::string foreign = "http://203.0.113.5:" + p;

  const RawReply post = http_raw(port, "POST", "/api/sessions", "{}", "Origin: " + foreign + "\r\n");
  EXPECT_EQ(post.status, 403) << post.body;
  EXPECT_EQ(json::parse(post.body)["field"], "Origin");

  const RawReply mine = http_raw(port, "POST", "/api/sessions", "{}", "Origin: http://127.0.0.1:" + p + "\r\n");
  ASSERT_EQ(mine.status, 201) << mine.body;
  const json s = json::parse(mine.body);
  const std::string ws = s["ws"];
  for (const std::string& o : {"http://10.0.0.1:" + p, "http://[2001:db8::1]:" + p, "http://192.168.1.9:" + p,
                               std::string("null"), "http://127.0.0.1:" + std::to_string(port + 1)}) {
    EXPECT_EQ(status_of(raw_exchange(port, upgrade_request(ws, port, "Origin: " + o + "\r\n"))), 403) << o;
    EXPECT_EQ(http_raw(port, "POST", "/api/sessions", "{}", "Origin: " + o + "\r\n").status, 403) << o;
  }
  // Loopback names at the server's port are its own origin on a loopback server.
  for (const std::string& o : {"http://127.0.0.1:" + p, "http://localhost:" + p, "http://[::1]:" + p}) {
    EXPECT_EQ(status_of(raw_exchange(port, upgrade_request(ws, port, "Origin: " + o + "\r\n"))), 101) << o;
  }
  EXPECT_TRUE(srv.alive());
}

TEST(SecurityOrigins, TheRuleAsAFunction) {
  AccessPolicy lo;  // a loopback server on 8080
  lo.port = 8080;
  EXPECT_TRUE(origin_allowed(lo, "", "127.0.0.1:8080"));  // no Origin: not a browser page
  EXPECT_TRUE(origin_allowed(lo, "http://localhost:8080", "127.0.0.1:8080"));
  EXPECT_TRUE(origin_allowed(lo, "http://127.0.0.1:8080", "localhost:8080"));
  EXPECT_FALSE(origin_allowed(lo, "http://203.0.113.5:8080", "127.0.0.1:8080"));
  EXPECT_TRUE(origin_allowed(lo, "http://localhost:9000", "localhost:9000"));  // ssh -L 9000:localhost:8080
  EXPECT_FALSE(origin_allowed(lo, "http://localhost:9000", "localhost:8080"));  // another local service's page
  EXPECT_FALSE(origin_allowed(lo, "https://127.0.0.1:8080", "127.0.0.1:8080"));     // we serve http only
  EXPECT_FALSE(origin_allowed(lo, "http://127.0.0.1:8080/x", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed(lo, "http://user@127.0.0.1:8080", "127.0.0.1:8080"));
  AccessPolicy off = lo;  // bound to every address, reached at 10.0.0.5:8080
  off.loopback = false;
  EXPECT_TRUE(origin_allowed(off, "http://10.0.0.5:8080", "10.0.0.5:8080"));
  EXPECT_TRUE(origin_allowed(off, "http://LAB.example:8080", "lab.example:8080") == false);  // not an allowed host
  off.allowed_hosts = {"lab.example"};
  EXPECT_TRUE(origin_allowed(off, "http://LAB.example:8080", "lab.example:8080"));
  EXPECT_FALSE(origin_allowed(off, "http://10.0.0.6:8080", "10.0.0.5:8080"));  // another machine's page
  EXPECT_FALSE(origin_allowed(off, "http://localhost:8080", "10.0.0.5:8080"));  // a page on the client's own machine
  EXPECT_FALSE(origin_allowed(off, "http://10.0.0.5:80", "10.0.0.5:8080"));
  EXPECT_TRUE(origin_allowed(off, "http://192.0.2.7:9000", "192.0.2.7:9000"));  // reached through a NAT's port 9000
  EXPECT_TRUE(origin_allowed(off, "http://lab.example.", "LAB.EXAMPLE"));      // port 80, a final dot, case
  EXPECT_TRUE(origin_allowed(off, "http://[2001:db8::5]:8080", "[2001:DB8::5]:8080"));
  off.allowed_origins = {"https://lab.example"};  // a TLS proxy in front
  EXPECT_TRUE(origin_allowed(off, "https://lab.example", "10.0.0.5:8080"));
}
