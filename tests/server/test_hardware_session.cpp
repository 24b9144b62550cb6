// A live session bound to a rig (flexlab serve --rig): over REST against flexlab-rig's
// emulator on loopback — the token is needed even on loopback, nothing moves before
// "arm", the e-stop always wins (no control key, latched, the run faults and says why),
// one session at a time drives the rig, and what a real rig cannot do is refused.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "hardware/emulator/rig_emulator.h"
#include "hardware/rig_key.h"
#include "model/json_fields.h"
#include "tests/server/test_client.h"

namespace flexlab {
namespace test_hardware_session {

using nlohmann::json;
using test::request;
using test::TestServer;
namespace http = test::http;

const std::string kToken = "hardware-test-token-0123456789";

json experiment() {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/rig_lshape_lqr.json");
  c["scenario"]["reference"].erase("changes");  // hold 90°: the session is unbounded anyway
  return c;
}

// The rig protocol's pre-shared key of both sides (docs/rig-protocol.md).
const RigKey kKey = random_rig_key();

struct Bench {
  RigEmulator emu{RigEmulatorConfig{experiment(), FLEXLAB_CONFIG_DIR, "127.0.0.1", 0, 1, {}, {}, kKey, false}};
  std::unique_ptr<TestServer> server;
  Bench() {
    emu.start();
    ServerOptions o;
    o.rig_url = "udp://127.0.0.1:" + std::to_string(emu.port());
    o.rig_key = kKey;
    o.token = kToken;
    server = std::make_unique<TestServer>(o);
  }
  test::Reply post(const std::string& target, const json& body, const std::string& key = "",
                   bool with_token = true) {
    test::Headers h;
    if (with_token) h["Authorization"] = "Bearer " + kToken;
    if (!key.empty()) h["X-Control-Key"] = key;
    return request(server->port, http::verb::post, target, body.dump(), h);
  }
  json status(const std::string& id) {
    return request(server->port, http::verb::get, "/api/sessions/" + id).json();
  }
};

// Waits (up to 3 s) for the session's status to satisfy pred.
template <class P>
json wait_for(Bench& b, const std::string& id, P pred) {
  json s;
  for (int i = 0; i < 300; ++i) {
    s = b.status(id);
    if (pred(s)) return s;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return s;
}

TEST(HardwareSession, ArmsOnlyWithTheTokenAndTheKeyAndEstopAlwaysWins) {
  Bench b;
  // A hardware server asks for its token even on loopback.
  EXPECT_EQ(b.post("/api/sessions", {{"experiment", experiment()}, {"hardware", true}}, "", false).status, 401u);
  const test::Reply created = b.post("/api/sessions", {{"experiment", experiment()}, {"hardware", true}});
  ASSERT_EQ(created.status, 201u) << created.body;
  const std::string id = created.json()["id"], key = created.json()["control_key"];
  const json rig = request(b.server->port, http::verb::get, "/api/rig").json();
  EXPECT_EQ(rig["session"], id);

  // Disarmed: the rig's brake holds and nothing it reports says armed.
  json s = wait_for(b, id, [](const json& s) { return s["rig"]["sensor_accepted"].get<long>() > 100; });
  EXPECT_EQ(s["state"], "running");
  EXPECT_FALSE(s["rig"]["armed"].get<bool>());
  EXPECT_FALSE(b.emu.stats().armed);
  EXPECT_GT(s["timing"]["periods"].get<long>(), 50);

  const std::string commands = "/api/sessions/" + id + "/commands";
  EXPECT_EQ(b.post(commands, {{"cmd", "arm"}}).status, 403u);  // no control key
  const test::Reply armed = b.post(commands, {{"cmd", "arm"}}, key);
  ASSERT_EQ(armed.status, 200u) << armed.body;
  for (int i = 0; i < 300 && !b.emu.stats().armed; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(b.emu.stats().armed);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the LQR holds the arm up
  EXPECT_NEAR(b.emu.stats().last_values[49] * 180 / 3.141592653589793, 90.0, 0.5);  // q is the last state

  // What a real rig cannot do is refused and changes nothing.
  for (const json& c : {json{{"cmd", "apply_force"}, {"node", 5}, {"force", {1, 0, 0}}, {"duration", 0.1}},
                        json{{"cmd", "set_plant"}, {"overrides", {{"E_scale", 2}}}}, json{{"cmd", "pause"}},
                        json{{"cmd", "speed"}, {"value", 2}}}) {
    const test::Reply r = b.post(commands, c, key);
    EXPECT_EQ(r.status, 400u) << c.dump();
    EXPECT_NE(r.json()["detail"].get<std::string>().find("hardware"), std::string::npos) << r.body;
  }
  EXPECT_TRUE(b.emu.stats().armed);

  // The e-stop needs neither the control key nor the token, and wins at once.
  const test::Reply stop = b.post("/api/sessions/" + id + "/estop", json::object(), "", false);
  ASSERT_EQ(stop.status, 200u) << stop.body;
  for (int i = 0; i < 100 && b.emu.stats().estops == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(b.emu.stats().estops, 1);
  EXPECT_FALSE(b.emu.stats().armed);
  s = wait_for(b, id, [](const json& s) { return s["state"] == "faulted"; });
  EXPECT_EQ(s["state"], "faulted");
  EXPECT_NE(s["error"].get<std::string>().find("e-stop"), std::string::npos) << s["error"];
  EXPECT_TRUE(s["rig"]["estopped"].get<bool>());
  EXPECT_EQ(b.post(commands, {{"cmd", "arm"}}, key).status, 400u);  // faulted: reset first

  // Recovery, explicitly: clear the latches, reset (a new connection), arm again.
  ASSERT_EQ(b.post(commands, {{"cmd", "clear_fault"}}, key).status, 200u);
  ASSERT_EQ(b.post(commands, {{"cmd", "reset"}}, key).status, 200u);
  s = wait_for(b, id, [](const json& s) { return s["state"] == "running" && s["rig"]["sensor_accepted"] > 50; });
  ASSERT_EQ(s["state"], "running") << s.dump();
  EXPECT_EQ(s["epoch"], 2);
  ASSERT_EQ(b.post(commands, {{"cmd", "arm"}}, key).status, 200u);
  for (int i = 0; i < 300 && !b.emu.stats().armed; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(b.emu.stats().armed);
  EXPECT_EQ(b.emu.stats().status & rigproto::kStatusEstop, 0u);
}

TEST(HardwareSession, OneSessionDrivesTheRigAndSimulatedSessionsHaveNoArming) {
  Bench b;
  const test::Reply first = b.post("/api/sessions", {{"experiment", experiment()}, {"hardware", true}});
  ASSERT_EQ(first.status, 201u) << first.body;
  const test::Reply second = b.post("/api/sessions", {{"experiment", experiment()}, {"hardware", true}});
  EXPECT_EQ(second.status, 400u);
  EXPECT_EQ(second.json()["field"], "body.hardware") << second.body;
  EXPECT_NE(second.json()["detail"].get<std::string>().find("in use"), std::string::npos) << second.body;

  const test::Reply sim = b.post("/api/sessions", {{"preset", "live_lshape"}});
  ASSERT_EQ(sim.status, 201u) << sim.body;
  const test::Reply arm = b.post("/api/sessions/" + sim.json()["id"].get<std::string>() + "/commands",
                                 {{"cmd", "arm"}}, sim.json()["control_key"]);
  EXPECT_EQ(arm.status, 400u);
  EXPECT_NE(arm.body.find("simulated"), std::string::npos) << arm.body;
  EXPECT_TRUE(b.status(sim.json()["id"])["rig"].is_null());
}

TEST(HardwareSession, AWatcherMayEstopButNotArm) {
  Bench b;
  const test::Reply created = b.post("/api/sessions", {{"experiment", experiment()}, {"hardware", true}});
  ASSERT_EQ(created.status, 201u) << created.body;
  const std::string id = created.json()["id"], key = created.json()["control_key"];
  ASSERT_EQ(b.post("/api/sessions/" + id + "/commands", {{"cmd", "arm"}}, key).status, 200u);
  test::WsClient watcher(b.server->port, created.json()["watch"].get<std::string>() + "?token=" + kToken);
  watcher.send(json{{"id", 1}, {"cmd", "arm"}}.dump());
  EXPECT_NE(watcher.read_json("error").dump().find("watches"), std::string::npos);
  watcher.send(json{{"id", 2}, {"cmd", "estop"}}.dump());
  const json ack = watcher.read_json("ack");
  EXPECT_EQ(ack["id"], 2);
  EXPECT_TRUE(ack["result"]["estopped"].get<bool>());
  for (int i = 0; i < 100 && b.emu.stats().estops == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(b.emu.stats().estops, 1);
  EXPECT_FALSE(b.emu.stats().armed);
}

TEST(HardwareSession, TheLastControlConnectionLeavingDisarmsTheRig) {
  Bench b;
  const test::Reply created = b.post("/api/sessions", {{"experiment", experiment()}, {"hardware", true}});
  ASSERT_EQ(created.status, 201u) << created.body;
  const std::string id = created.json()["id"], key = created.json()["control_key"];
  {
    test::WsClient control(b.server->port, created.json()["ws"].get<std::string>() + "&token=" + kToken);
    control.read_json("status");
    control.send(json{{"id", 1}, {"cmd", "arm"}}.dump());
    EXPECT_TRUE(control.read_json("ack")["result"]["armed"].get<bool>());
    for (int i = 0; i < 300 && !b.emu.stats().armed; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_TRUE(b.emu.stats().armed);
    control.close();
  }
  const json s = wait_for(b, id, [](const json& s) { return !s["rig"]["armed"].get<bool>(); });
  EXPECT_FALSE(s["rig"]["armed"].get<bool>());
  for (int i = 0; i < 300 && b.emu.stats().armed; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(b.emu.stats().armed);
  EXPECT_EQ(s["state"], "running");  // disarmed, not faulted: arming again works
}

TEST(HardwareSession, NoRigConfiguredOrNoneAnsweringIsAClearError) {
  TestServer plain;
  const test::Reply r = request(plain.port, http::verb::post, "/api/sessions", json{{"hardware", true}}.dump());
  EXPECT_EQ(r.status, 400u);
  EXPECT_NE(r.body.find("no rig"), std::string::npos) << r.body;

  ServerOptions o;
  o.rig_url = "udp://127.0.0.1:9";  // nothing answers there
  o.rig_key = kKey;
  o.token = kToken;
  TestServer deaf(o);
  const test::Reply d = request(deaf.port, http::verb::post, "/api/sessions",
                                json{{"experiment", experiment()}, {"hardware", true}}.dump(),
                                {{"Authorization", "Bearer " + kToken}});
  EXPECT_EQ(d.status, 400u);
  EXPECT_NE(d.body.find("no answer to HELLO"), std::string::npos) << d.body;
}

}  // namespace test_hardware_session
}  // namespace flexlab
