// The bad-input suite: while one client streams session B, session A and the
// server get malformed JSON, wrong types, NaN/Inf, out-of-range values, unknown
// fields and commands, deep nesting, an oversize message and body, path
// traversal, a cross-origin upgrade, a command without the key and a command
// flood. Each gets its documented error; the server stays up, A keeps running,
// and B's stream loses not one row.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "server/protocol.h"
#include "test_client.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

TEST(BadInput, EachGetsItsErrorAndNothingElseIsDisturbed) {
  TestServer s;
  const json a = request(s.port, http::verb::post, "/api/sessions", "{}").json();
  const json b = request(s.port, http::verb::post, "/api/sessions", "{}").json();

  // B's client: every frame's rows must follow the previous frame's.
  std::atomic<bool> done{false};
  long b_rows = 0, b_gaps = 0, b_lost = 0;
  std::string b_failure;
  std::thread watcher([&] {
    try {
      WsClient ws(s.port, b["watch"].get<std::string>());
      std::uint64_t next = 0;
      bool first = true;
      while (!done) {
        const std::string m = ws.read();
        if (ws.text()) continue;
        const DecodedFrame f = decode_frame(m);
        if (!first && f.header.first_seq != next) ++b_gaps;
        b_lost += static_cast<long>(f.header.lost);
        first = false;
        next = f.header.first_seq + f.header.rows;
        b_rows += f.header.rows;
      }
    } catch (const std::exception& e) {
      b_failure = e.what();
    }
  });

  struct JoinAtExit {  // the watcher ends even when an assertion below throws
    std::atomic<bool>& done;
    std::thread& t;
    ~JoinAtExit() {
      done = true;
      if (t.joinable()) t.join();
    }
  } join_at_exit{done, watcher};

  {  // WebSocket commands to A: each answered by an error naming the field.
    WsClient ws(s.port, a["ws"].get<std::string>());
    ws.read_json("layout");
    const std::pair<std::string, std::string> cases[] = {
        {"{\"cmd\": \"pause\"", ""},                                           // malformed
        {"[1, 2]", ""},                                                        // not an object
        {R"({"cmd": 5})", "cmd"},                                              // wrong type
        {R"({"cmd": "speed", "value": NaN})", ""},                             // NaN is not JSON
        {R"({"cmd": "speed", "value": 1e400})", ""},                           // Inf
        {R"({"cmd": "speed", "value": 0.01})", "value"},                       // out of range
        {R"({"cmd": "speed", "value": "fast"})", "value"},                     // wrong type
        {R"({"cmd": "speed", "value": 2, "turbo": true})", "turbo"},           // unknown field
        {R"({"cmd": "self_destruct"})", "cmd"},                                // unknown command
        {R"({"cmd": "apply_force", "node": 0, "force": [0, 1, 0], "duration": 1})", "node"},
        {R"({"cmd": "apply_force", "node": 5, "force": [0, 1e9, 0], "duration": 1})", "force[1]"},
        {R"({"cmd": "apply_force", "node": 5, "force": [0, 1, 0], "duration": -1})", "duration"},
        {R"({"cmd": "step", "count": 2.5})", "count"},
        {R"({"cmd": "set_controller", "spec": {"type": "mpc", "Hp": 1000000}})", "spec.Hp"},
        {R"({"cmd": "set_controller", "patch": {"R": -1}})", "patch.R"},
        {R"({"cmd": "set_plant", "overrides": {"E_scale": -2}})", "overrides.E_scale"},
        {R"({"cmd": "preset", "name": "../../etc/passwd"})", "name"},
        {std::string(100, '[') + std::string(100, ']'), ""},                   // nesting
    };
    for (const auto& [text, field] : cases) {
      ws.send(text);
      json e;
      ASSERT_NO_THROW(e = ws.read_json("error")) << text;
      EXPECT_EQ(e["field"], field) << text << " → " << e.dump();
    }
    // An oversize message closes this connection (1009), nothing else. The server may
    // close before the client has finished sending it (then the send itself fails).
    EXPECT_THROW(
        {
          ws.send(std::string(100 * 1024, ' '));
          while (true) ws.read();
        },
        std::exception);
  }
  // A's REST door.
  const std::string id = a["id"], key = a["control_key"];
  const std::string cmds = "/api/sessions/" + id + "/commands";
  EXPECT_EQ(request(s.port, http::verb::post, cmds, R"({"cmd": "pause"})").status, 403u);  // no key
  EXPECT_EQ(request(s.port, http::verb::post, cmds, "{oops", {{"X-Control-Key", key}}).status, 400u);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/sessions", std::string(4 << 20, 'x')).status, 413u);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/sessions", R"({"speed": 1e400})").json()["field"], "body");
  EXPECT_EQ(request(s.port, http::verb::get, "/../../etc/passwd").status, 400u);
  EXPECT_EQ(request(s.port, http::verb::get, "/api/nowhere").status, 404u);
  EXPECT_EQ(request(s.port, http::verb::put, "/api/sessions").status, 405u);
  EXPECT_EQ(upgrade_status(s.port, a["ws"].get<std::string>(), {{"Origin", "http://evil.example"}}), 403u);
  int limited = 0;
  for (int i = 0; i < 150; ++i) {  // a flood: the rate limit (burst 100, 50/s) answers 429
    limited += request(s.port, http::verb::post, cmds, R"({"cmd": "set_reference", "value": 1.5707963267948966})",
                       {{"X-Control-Key", key}})
                   .status == 429;
  }
  EXPECT_GT(limited, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  done = true;
  watcher.join();

  EXPECT_TRUE(b_failure.empty()) << b_failure;
  EXPECT_EQ(b_gaps, 0);
  EXPECT_EQ(b_lost, 0);
  EXPECT_GT(b_rows, 200);  // B streamed throughout (about 0.8 s at 1 kHz)
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);
  EXPECT_EQ(request(s.port, http::verb::get, "/api/sessions/" + id).json()["state"], "running");
  EXPECT_EQ(request(s.port, http::verb::get, "/api/sessions/" + b["id"].get<std::string>()).json()["state"], "running");
}
