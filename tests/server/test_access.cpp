// Access rules (server/access.h): Host and Origin allowlists against DNS
// rebinding and cross-site requests, the access token off loopback — as
// functions and over the wire on a server bound to every address.
#include <gtest/gtest.h>

#include "server/access.h"
#include "test_client.h"

using namespace flexlab;
using namespace flexlab::test;

TEST(Access, HostsOriginsAndTokens) {
  AccessPolicy p;
  p.port = 8080;
  p.allowed_hosts = {"lab.example"};
  EXPECT_TRUE(host_allowed(p, "127.0.0.1:8080"));
  EXPECT_TRUE(host_allowed(p, "localhost:8080"));
  EXPECT_TRUE(host_allowed(p, "[::1]:8080"));
  EXPECT_TRUE(host_allowed(p, "lab.example"));
  EXPECT_FALSE(host_allowed(p, "attacker.example:8080"));  // a rebound name
  EXPECT_FALSE(host_allowed(p, ""));
  EXPECT_TRUE(origin_allowed(p, "", "127.0.0.1:8080"));  // not a browser page
  EXPECT_TRUE(origin_allowed(p, "http://127.0.0.1:8080", "127.0.0.1:8080"));
  EXPECT_TRUE(origin_allowed(p, "http://[::1]:8080", "[::1]:8080"));
  EXPECT_FALSE(origin_allowed(p, "http://127.0.0.1:9999", "127.0.0.1:8080"));  // another local service's page
  EXPECT_FALSE(origin_allowed(p, "http://evil.example:8080", "evil.example:8080"));
  EXPECT_FALSE(origin_allowed(p, "null", "127.0.0.1:8080"));
  p.allowed_origins = {"https://lab.example"};
  EXPECT_TRUE(origin_allowed(p, "https://lab.example", "lab.example"));
  EXPECT_TRUE(token_ok(p, "", ""));  // no token configured
  p.token = "0123456789abcdef0123";
  EXPECT_FALSE(token_ok(p, "", ""));
  EXPECT_FALSE(token_ok(p, "Bearer 0123456789abcdef012", ""));
  EXPECT_TRUE(token_ok(p, "Bearer 0123456789abcdef0123", ""));
  EXPECT_TRUE(token_ok(p, "", "0123456789abcdef0123"));
  EXPECT_EQ(generate_token().size(), 64u);
  EXPECT_NE(generate_token(), generate_token());
  EXPECT_EQ(query_value("/ws/sessions/s1?a=1&control=k%20y", "control"), "k y");
  EXPECT_EQ(query_value("/x", "control"), "");
}

TEST(Access, OffLoopbackEveryStateChangeNeedsTheToken) {
  ServerOptions o;
  o.host = "0.0.0.0";  // every address: a token is generated
  TestServer s(o);
  const std::string token = s.server.token();
  ASSERT_EQ(token.size(), 64u);
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);  // reading is open
  const Reply no = request(s.port, http::verb::post, "/api/sessions", "{}");
  EXPECT_EQ(no.status, 401u);
  EXPECT_EQ(no.json()["field"], "token");
  EXPECT_EQ(request(s.port, http::verb::post, "/api/sessions", "{}", {{"Authorization", "Bearer wrong"}}).status, 401u);
  const Reply yes = request(s.port, http::verb::post, "/api/sessions", "{}", {{"Authorization", "Bearer " + token}});
  ASSERT_EQ(yes.status, 201u) << yes.body;
  const std::string ws = yes.json()["ws"];
  EXPECT_EQ(upgrade_status(s.port, ws), 401u);                     // control without the token
  EXPECT_EQ(upgrade_status(s.port, ws + "&token=" + token), 0u);  // with it
  EXPECT_EQ(upgrade_status(s.port, yes.json()["watch"].get<std::string>()), 0u);  // watching is reading
  // DNS rebinding and cross-site posts are refused even with the token.
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health", "", {{"Host", "rebound.example"}}).status, 403u);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/sessions", "{}",
                    {{"Authorization", "Bearer " + token}, {"Origin", "http://evil.example"}})
                .status,
            403u);
}
