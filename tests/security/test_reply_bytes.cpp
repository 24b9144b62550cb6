// Hardening item 1: one request with invalid UTF-8 ended the process (the upgrade
// path echoed it into JSON outside any try/catch: nlohmann's type_error.316), and
// plain HTTP with an overlong '.' (%c0%ae) answered 500. Every reply path must
// survive any byte; no exception may leave a connection handler.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server_process.h"

using namespace flexlab::test;
using nlohmann::json;

namespace test_reply_bytes {

// A reply body is valid JSON (strictly: nlohmann refuses invalid UTF-8 when parsing).
bool json_body(const std::string& body) {
  try {
    const json j = json::parse(body);
    return !j.is_discarded();
  } catch (const std::exception&) {
    return false;
  }
}

std::string session_of(unsigned short port) {
  const RawReply r = http_raw(port, "POST", "/api/sessions", "{}");
  if (r.status != 201) throw std::runtime_error("session: " + r.body);
  return json::parse(r.body)["id"];
}

TEST(SecurityReplyBytes, InvalidUtf8InAnUpgradePathOrOriginIsRefusedAndTheServerGoesOn) {
  ServerProcess srv({});
  const unsigned short port = srv.port();
  const std::string id = session_of(port);

  // The reproduction: the process ended on either request.
  std::string res = raw_exchange(port, upgrade_request("/ws/\xff", port));
  EXPECT_EQ(status_of(res), 404) << res;
  EXPECT_TRUE(json_body(body_of(res))) << body_of(res);
  ASSERT_TRUE(srv.alive()) << "the server died on GET /ws/\\xff";

  res = raw_exchange(port, upgrade_request("/ws/sessions/" + id, port, "Origin: http://\xff\r\n"));
  EXPECT_EQ(status_of(res), 403) << res;
  EXPECT_TRUE(json_body(body_of(res))) << body_of(res);
  EXPECT_NE(body_of(res).find("\"field\":\"Origin\""), std::string::npos) << body_of(res);
  ASSERT_TRUE(srv.alive()) << "the server died on Origin: http://\\xff";

  // The overlong '.' is not a path: 400, not 500.
  const RawReply dots = http_raw(port, "GET", "/%c0%ae%c0%ae/x");
  EXPECT_EQ(dots.status, 400) << dots.body;
  EXPECT_TRUE(json_body(dots.body)) << dots.body;

  // The class, not the one input: every high byte in every place a client's text is
  // read or echoed. No 500, every body valid JSON, the process alive.
  for (int b = 0x80; b <= 0xff; b += 7) {
    const std::string x(1, static_cast<char>(b));
    const std::vector<RawReply> replies = {
        http_raw(port, "GET", "/" + x),
        http_raw(port, "GET", "/api/" + x),
        http_raw(port, "GET", "/api/mechanisms/" + x),
        http_raw(port, "GET", "/api/modes?mechanism=" + x + "&q=0"),
        http_raw(port, "GET", "/api/bode?mechanism=lshape&q=90&outputs=" + x),
        http_raw(port, "GET", "/api/sessions/" + x),
        http_raw(port, "POST", "/api/sessions", "{\"preset\": \"" + x + "\"}"),
        http_raw(port, "POST", "/api/sessions/" + id + "/commands", "{\"cmd\": \"" + x + "\"}",
                 "X-Control-Key: " + x + "\r\n"),
        http_raw(port, "POST", "/api/runs", "{\"name\": \"" + x + "\"}"),
        http_raw(port, "POST", "/api/sessions", "{}", "Origin: http://" + x + ":1\r\n"),
    };
    // The Host itself (http_raw writes its own: a raw request with this one only).
    const std::string host_only = raw_exchange(port, "GET /api/health HTTP/1.1\r\nHost: " + x + "\r\n\r\n");
    EXPECT_EQ(status_of(host_only), 403) << "byte " << b << ": " << host_only;
    EXPECT_TRUE(json_body(body_of(host_only))) << body_of(host_only);
    for (const RawReply& r : replies) {
      EXPECT_GT(r.status, 0) << "byte " << b;
      EXPECT_NE(r.status, 500) << "byte " << b << ": " << r.body;
      EXPECT_TRUE(json_body(r.body)) << "byte " << b << ": " << r.body;
    }
    res = raw_exchange(port, upgrade_request("/ws/sessions/" + id + "?control=" + x, port,
                                             "Origin: http://127.0.0.1:" + x + "\r\nX-" + x + ": " + x + "\r\n"));
    EXPECT_GT(status_of(res), 0) << "byte " << b;
    EXPECT_NE(status_of(res), 500) << "byte " << b;
    ASSERT_TRUE(srv.alive()) << "byte " << b;
  }
  // A target of 16 KiB (std::regex recurses per character): 414, and on.
  EXPECT_EQ(http_raw(port, "GET", "/api/runs/" + std::string(16000, 'A')).status, 414);
  EXPECT_EQ(status_of(raw_exchange(port, upgrade_request("/ws/sessions/" + std::string(16000, 'A'), port))), 414);
  // Two Host headers: a proxy reading the last would route what we checked the first of.
  EXPECT_EQ(status_of(raw_exchange(port, "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nHost: evil.example\r\n\r\n")),
            400);
  EXPECT_EQ(http_raw(port, "GET", "/api/health").status, 200);
  EXPECT_EQ(http_raw(port, "GET", "/api/sessions/" + id).status, 200);  // the session went on
}

}  // namespace test_reply_bytes
