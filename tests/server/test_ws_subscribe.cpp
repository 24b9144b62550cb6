// Protocol 3's subscription over loopback with a real WebSocket client
// (docs/protocol.md §5 subscribe, §3.4 frame v3, §3.8 subscription): a client
// connected with ?protocol=3 gets every column as float64 until it subscribes; after
// `subscribe` its frames carry only the named columns, column-major, as float32,
// with no row missing across the switch; each value is the float32 rounding of the
// server's own float64 telemetry (GET …/telemetry, an independent path); bad
// subscriptions name the entry and change nothing; the subscription survives a reset
// under a new number; v2 clients are served as before; permessage-deflate is agreed
// with a client that offers it, and a compressed bomb is refused by size.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <thread>

#include "server/protocol.h"
#include "test_client.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_ws_subscribe {

json create_session(unsigned short port) {
  const Reply r = request(port, http::verb::post, "/api/sessions", "{}");
  EXPECT_EQ(r.status, 201u) << r.body;
  return r.json();
}

std::string v3(const json& created, const char* which = "ws") {
  const std::string path = created[which].get<std::string>();
  return path + (path.find('?') == std::string::npos ? "?" : "&") + "protocol=3";
}

// The next binary frame (text messages before it are skipped; `texts` gets them).
DecodedFrame next_frame(WsClient& ws, std::vector<json>* texts = nullptr) {
  for (;;) {
    const std::string m = ws.read();
    if (!ws.text()) return decode_frame(m);
    if (texts) texts->push_back(json::parse(m));
  }
}

json reply_to(WsClient& ws, int id) {
  for (int i = 0; i < 10000; ++i) {
    const std::string m = ws.read();
    if (!ws.text()) continue;
    const json j = json::parse(m);
    if ((j["type"] == "ack" || j["type"] == "error") && j.value("id", -1) == id) return j;
  }
  throw std::runtime_error("no reply");
}

TEST(WsSubscribe, FramesCarryTheSubscribedColumnsAsFloat32WithNoRowMissing) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, v3(created));
  EXPECT_EQ(ws.read_json("hello")["protocol"], 3);
  const json layout = ws.read_json("layout");
  const json& cols = layout["columns"];

  // Before any subscribe: version 3, subscription 0, every column, float64.
  DecodedFrame f = next_frame(ws);
  EXPECT_EQ(f.header.version, 3);
  EXPECT_EQ(f.header.subscription, 0u);
  EXPECT_EQ(f.header.cols, cols.size());
  EXPECT_EQ(f.bytes_per_value, 8u);
  EXPECT_EQ(f.header.nodes, 5u);
  std::uint64_t next = f.header.first_seq + f.header.rows;

  const std::vector<std::string> wanted = {"t", "true.q", "ref.0", "tau.0", "true.u25"};
  ws.send(json{{"id", 5}, {"cmd", "subscribe"}, {"columns", wanted}}.dump());
  std::vector<json> texts;
  std::map<std::uint64_t, std::vector<double>> got;  // seq → the subscribed values
  bool switched = false;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(1500)) {
    f = next_frame(ws, &texts);
    ASSERT_EQ(f.header.lost, 0u);
    ASSERT_EQ(f.header.first_seq, next) << "rows are consecutive across the switch";
    next = f.header.first_seq + f.header.rows;
    if (f.header.subscription == 0) {
      ASSERT_FALSE(switched) << "no frame of the old subscription after the new one";
      continue;
    }
    if (!switched) {  // the ack came before the first frame of the new subscription
      ASSERT_FALSE(texts.empty());
      const json& ack = texts.back();
      ASSERT_EQ(ack["type"], "ack") << ack.dump();
      EXPECT_EQ(ack["id"], 5);
      EXPECT_EQ(ack["result"]["subscription"], f.header.subscription);
      EXPECT_EQ(ack["result"]["columns"], json(wanted));
      EXPECT_EQ(ack["result"]["precision"], "float32");
      EXPECT_EQ(ack["result"]["epoch"], f.header.epoch);
    }
    switched = true;
    ASSERT_EQ(f.header.cols, wanted.size());
    ASSERT_EQ(f.bytes_per_value, 4u);
    ASSERT_TRUE(f.header.flags & kFrameFloat32);
    ASSERT_EQ(f.header.state_size, 50u);
    ASSERT_EQ(f.poses.size(), 35u);
    for (std::uint32_t r = 0; r < f.header.rows; ++r) {
      got[f.header.first_seq + r] = {f.telemetry.begin() + r * wanted.size(), f.telemetry.begin() + (r + 1) * wanted.size()};
    }
  }
  ASSERT_TRUE(switched);
  ASSERT_GT(got.size(), 1000u);

  // Each value is the float32 rounding of the server's float64 telemetry (the REST window).
  const json tel = request(s.port, http::verb::get, "/api/sessions/" + created["id"].get<std::string>() + "/telemetry").json();
  const std::uint64_t first = tel["first_seq"];
  std::size_t compared = 0;
  for (const auto& [seq, values] : got) {
    if (seq < first || seq - first >= tel["rows"].size()) continue;
    const json& row = tel["rows"][seq - first];
    for (std::size_t c = 0; c < wanted.size(); ++c) {
      std::size_t k = 0;
      while (cols[k] != wanted[c]) ++k;
      const double v64 = row[k].is_null() ? std::nan("") : row[k].get<double>();
      const double expected = static_cast<double>(static_cast<float>(v64));
      if (std::isnan(expected)) EXPECT_TRUE(std::isnan(values[c]));
      else ASSERT_EQ(values[c], expected) << wanted[c] << " at seq " << seq;
    }
    ++compared;
  }
  EXPECT_GT(compared, 1000u);
}

TEST(WsSubscribe, BadSubscriptionsNameTheEntryAndChangeNothing) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, v3(created, "watch"));  // a watcher may subscribe: it is this connection's own setting
  const json layout = ws.read_json("layout");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"id": 1, "cmd": "subscribe", "columns": ["t", "nope"]})", "columns[1]"},
      {R"({"id": 2, "cmd": "subscribe", "columns": ["t", "true.q", "t"]})", "columns[2]"},
      {R"({"id": 3, "cmd": "subscribe", "columns": "t"})", "columns"},
      {R"({"id": 4, "cmd": "subscribe", "columns": [1]})", "columns[0]"},
      {R"({"id": 5, "cmd": "subscribe", "columns": ["t q"]})", "columns[0]"},
      {R"({"id": 6, "cmd": "subscribe", "columns": ["t"], "precision": "float16"})", "precision"},
      {R"({"id": 7, "cmd": "subscribe"})", "columns"},
      {R"({"id": 8, "cmd": "subscribe", "columns": null, "rate": 3})", "rate"},
  };
  for (const auto& [text, field] : cases) {
    ws.send(text);
    const int id = json::parse(text)["id"];
    const json r = reply_to(ws, id);
    EXPECT_EQ(r["type"], "error") << text;
    EXPECT_EQ(r["field"], field) << text << " → " << r.dump();
  }
  // A flood of subscribes from a watcher is rate limited like commands (burst 100, 50/s):
  // of 300 sent at once the ones past the burst are refused, every one is answered.
  for (int i = 0; i < 300; ++i) ws.send(json{{"id", 1000 + i}, {"cmd", "subscribe"}, {"columns", {"t"}}}.dump());
  int acks = 0, limited = 0;
  for (int i = 0; i < 300; ++i) {
    const json r = reply_to(ws, 1000 + i);
    if (r["type"] == "ack") ++acks;
    else if (r["detail"].get<std::string>().find("rate limited") != std::string::npos) ++limited;
  }
  EXPECT_EQ(acks + limited, 300);
  // (the bucket held ≤ 100 tokens, a few spent on the refusals above that passed the parser,
  // and refills at 50/s while the 300 are read)
  EXPECT_GE(limited, 140);
  EXPECT_GE(acks, 90);
  EXPECT_LE(acks, 160);
  ws.send(R"({"id": 20, "cmd": "subscribe", "columns": null, "precision": "float64"})");
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the bucket refills
  ws.send(R"({"id": 21, "cmd": "subscribe", "columns": null, "precision": "float64"})");
  ASSERT_EQ(reply_to(ws, 21)["type"], "ack");
  // Nothing changed by the refused ones: every column, float64.
  DecodedFrame f;
  do f = next_frame(ws); while (f.header.cols != layout["columns"].size());
  EXPECT_EQ(f.bytes_per_value, 8u);
  // null: every column, as asked (float64 here).
  ws.send(R"({"id": 9, "cmd": "subscribe", "columns": null, "precision": "float64"})");
  const json ok = reply_to(ws, 9);
  ASSERT_EQ(ok["type"], "ack") << ok.dump();
  EXPECT_EQ(ok["result"]["columns"], layout["columns"]);
  EXPECT_EQ(ok["result"]["precision"], "float64");
}

TEST(WsSubscribe, TheSubscriptionSurvivesAResetUnderANewNumber) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, v3(created));
  ws.read_json("layout");
  ws.send(R"({"id": 1, "cmd": "subscribe", "columns": ["t", "true.q"]})");
  const json ack = reply_to(ws, 1);
  ASSERT_EQ(ack["type"], "ack") << ack.dump();
  const std::uint32_t before = ack["result"]["subscription"];
  ws.send(R"({"id": 2, "cmd": "reset"})");
  const json layout = ws.read_json("layout");
  const json sub = ws.read_json("subscription");
  EXPECT_EQ(sub["epoch"], layout["epoch"]);
  EXPECT_GT(sub["subscription"].get<std::uint32_t>(), before);
  EXPECT_EQ(sub["columns"], json({"t", "true.q"}));
  EXPECT_EQ(sub["dropped"], json::array());
  DecodedFrame f;
  do f = next_frame(ws); while (f.header.epoch != layout["epoch"]);
  EXPECT_EQ(f.header.subscription, sub["subscription"]);
  EXPECT_EQ(f.header.cols, 2u);
}

TEST(WsSubscribe, ProtocolTwoClientsAreServedAsBefore) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, created["ws"].get<std::string>());
  EXPECT_EQ(ws.read_json("hello")["protocol"], 2);
  const json layout = ws.read_json("layout");
  const DecodedFrame f = next_frame(ws);
  EXPECT_EQ(f.header.version, 2);
  EXPECT_EQ(f.header.cols, layout["columns"].size());
  ws.send(R"({"id": 1, "cmd": "subscribe", "columns": ["t"]})");
  const json r = reply_to(ws, 1);
  EXPECT_EQ(r["type"], "error");
  EXPECT_EQ(r["field"], "cmd");
  // Over REST it is a connection's setting, not the session's.
  const Reply rest = request(s.port, http::verb::post, "/api/sessions/" + created["id"].get<std::string>() + "/commands",
                             R"({"cmd": "subscribe", "columns": ["t"]})", {{"X-Control-Key", created["control_key"]}});
  EXPECT_EQ(rest.status, 400u) << rest.body;
  EXPECT_EQ(rest.json()["field"], "cmd");
  // An unknown version is refused at the upgrade, naming the parameter.
  const std::string bad = created["watch"].get<std::string>() + "?protocol=9";
  EXPECT_EQ(upgrade_status(s.port, bad), 400u);
}

TEST(WsSubscribe, DeflateIsAgreedWithAClientThatOffersItAndABombIsRefusedBySize) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, v3(created), {}, /*deflate=*/true);
  EXPECT_NE(std::string(ws.response()[http::field::sec_websocket_extensions]).find("permessage-deflate"),
            std::string::npos);
  ws.read_json("layout");
  ws.send(R"({"id": 1, "cmd": "subscribe", "columns": ["t", "true.q"]})");
  ASSERT_EQ(reply_to(ws, 1)["type"], "ack");
  DecodedFrame f;
  do f = next_frame(ws); while (f.header.subscription == 0 || f.header.rows == 0);
  EXPECT_EQ(f.header.cols, 2u);

  // 8 MB of spaces deflate to a few kB; inflated they exceed the 64 KiB message limit: closed (1009).
  WsClient bomb(s.port, v3(created, "watch"), {}, /*deflate=*/true);
  bomb.read_json("layout");
  EXPECT_THROW({
    bomb.send(R"({"cmd": "display", "rate": 30, "x": ")" + std::string(8 << 20, ' ') + "\"}");
    for (int i = 0; i < 1000; ++i) bomb.read();
  }, beast::system_error);
  // The session and the first client go on.
  const auto t = f.header.t;
  do f = next_frame(ws); while (f.header.t < t + 0.5);
  EXPECT_EQ(f.header.lost, 0u);

  // A server started without it does not agree to it.
  ServerOptions o;
  o.ws_deflate = false;
  TestServer plain(o);
  const json c2 = create_session(plain.port);
  WsClient ws2(plain.port, v3(c2), {}, /*deflate=*/true);
  EXPECT_EQ(std::string(ws2.response()[http::field::sec_websocket_extensions]), "");
  EXPECT_EQ(next_frame(ws2).header.version, 3);
}

}  // namespace test_ws_subscribe
