// The live protocol end to end over loopback with a real WebSocket client: a
// session made over REST streams hello, layout and frames whose telemetry rows
// are every period in order; a command changes the response and is acked; a
// watcher may not command; bad commands get errors naming the field and the
// stream goes on; a cross-origin or wrong-key upgrade is refused.
#include <gtest/gtest.h>

#include <numbers>
#include <thread>

#include "server/protocol.h"
#include "server/rest_api.h"
#include "test_client.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_ws_protocol {

std::size_t index_of(const json& columns, const std::string& name) {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  throw std::runtime_error("no column " + name);
}

json create_session(unsigned short port, const json& body = json::object()) {
  const Reply r = request(port, http::verb::post, "/api/sessions", body.dump());
  EXPECT_EQ(r.status, 201u) << r.body;
  return r.json();
}

TEST(WsProtocol, StreamsEveryPeriodAndACommandChangesTheResponse) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, created["ws"].get<std::string>());
  const json hello = ws.read_json("hello");
  EXPECT_EQ(hello["protocol"], kProtocolDefault);  // no ?protocol=: version 2 (test_ws_subscribe: 3)
  EXPECT_EQ(hello["role"], "control");
  const json layout = ws.read_json("layout");
  const json& cols = layout["columns"];
  const std::size_t nc = cols.size(), it = index_of(cols, "t"), iq = index_of(cols, "true.q"),
                    ir = index_of(cols, "ref.0");
  EXPECT_EQ(layout["scene"]["nodes"].size(), 5u);

  // 1.5 s of frames: rows consecutive by seq and by t, none lost; poses for 5 nodes.
  std::uint64_t next = 0;
  bool first = true;
  long rows = 0, frames = 0;
  double last_t = -1, q_before = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(1500)) {
    const std::string m = ws.read();
    if (ws.text()) continue;
    const DecodedFrame f = decode_frame(m);
    ++frames;
    ASSERT_EQ(f.header.cols, nc);
    ASSERT_EQ(f.header.nodes, 5u);
    ASSERT_EQ(f.header.state_size, 50u);
    EXPECT_EQ(f.header.lost, 0u);
    if (!first) {
      ASSERT_EQ(f.header.first_seq, next);
    }
    first = false;
    for (std::uint32_t i = 0; i < f.header.rows; ++i) {
      const double t = f.telemetry[i * nc + it];
      if (last_t >= 0) {
        ASSERT_NEAR(t - last_t, 1e-3, 1e-9);
      }
      last_t = t;
      q_before = f.telemetry[i * nc + iq];
    }
    next = f.header.first_seq + f.header.rows;
    rows += f.header.rows;
    // The tip pose is the arm's: 0.5 m from the motor axis in the plane, at q ≈ 90°;
    // its rigid (ERLS) pose is exactly there, the deformed one a sag away.
    ASSERT_EQ(f.rigid_poses.size(), f.poses.size());
    const double* tip = &f.poses[4 * 7];
    const double* rigid = &f.rigid_poses[4 * 7];
    const double q = f.state[49];  // the last state label is q
    EXPECT_NEAR(rigid[0], 0.5 * std::cos(q), 1e-12);
    EXPECT_NEAR(rigid[1], 0.5 * std::sin(q), 1e-12);
    const double sag = std::hypot(tip[0] - rigid[0], tip[1] - rigid[1], tip[2] - rigid[2]);
    EXPECT_GT(sag, 1e-5);
    EXPECT_LT(sag, 0.01);
  }
  EXPECT_GT(rows, 1300);
  EXPECT_GT(frames, 30);  // ~30 Hz
  EXPECT_NEAR(q_before, std::numbers::pi / 2, 1e-3);

  // The equilibrium pose (what the page exaggerates about): the rigid pose plus the
  // static sag under gravity, against beam formulas at q = 90° (link 1 vertical, link 2
  // along +z; both bend about x with I = 0.03·0.01³/12): link 2's weight w·L2 puts
  // M = w·L2²/2 on link 1's top, turning the joint θ = M·L1/(EI) and moving it
  // M·L1²/(2EI) along +z; the tip sags L2·θ + w·L2⁴/(8EI) (a cantilever under its
  // own weight). Euler–Bernoulli: the FE model's cubic beams are exact for both.
  // And the arm at rest stays near that pose: its deformation about it is small.
  {
    const double E = 2e11, EI = E * 0.03 * 1e-6 / 12, w = 7850 * 3e-4 * 9.81, L = 0.5, M = w * L * L / 2;
    const double theta = M * L / EI, sag = L * theta + w * std::pow(L, 4) / (8 * EI), joint_z = M * L * L / (2 * EI);
    DecodedFrame f;
    do {
      const std::string m = ws.read();
      if (ws.text()) continue;
      f = decode_frame(m);
    } while (f.header.t < 3.0);
    ASSERT_EQ(f.equilibrium_poses.size(), f.poses.size());
    const double* tip = &f.poses[4 * 7];
    const double* rigid = &f.rigid_poses[4 * 7];
    const double* eq = &f.equilibrium_poses[4 * 7];
    EXPECT_NEAR(eq[1] - rigid[1], -sag, 0.01 * sag) << "the tip's static sag along −y";
    EXPECT_NEAR(eq[2] - rigid[2], joint_z, 0.02 * joint_z) << "the tip moved along +z with the joint";
    EXPECT_NEAR(eq[0], rigid[0], 1e-3 * sag);
    const double about_eq = std::hypot(tip[0] - eq[0], tip[1] - eq[1], tip[2] - eq[2]);
    EXPECT_LT(about_eq, 0.05 * sag) << "at rest the tip is near its equilibrium pose";
  }

  // A command: the reference goes to 100°; acked with its id; q follows.
  const double target = 100 * std::numbers::pi / 180;
  ws.send(json{{"id", 42}, {"cmd", "set_reference"}, {"value", {target}}}.dump());
  const json ack = ws.read_json("ack");
  EXPECT_EQ(ack["id"], 42);
  EXPECT_EQ(ack["cmd"], "set_reference");
  double q_after = 0, r_after = 0;
  const auto t1 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t1 < std::chrono::milliseconds(1500)) {
    const std::string m = ws.read();
    if (ws.text()) continue;
    const DecodedFrame f = decode_frame(m);
    if (f.header.rows == 0) continue;
    q_after = f.telemetry[(f.header.rows - 1) * nc + iq];
    r_after = f.telemetry[(f.header.rows - 1) * nc + ir];
  }
  EXPECT_EQ(r_after, target);
  EXPECT_NEAR(q_after, target, 0.02 * 10 * std::numbers::pi / 180);  // within 2 % of the 10° step

  // Bad commands: errors naming the field; the stream goes on.
  ws.send(R"({"id": 1, "cmd": "apply_force", "node": 99, "force": [0, 1, 0], "duration": 1})");
  json err = ws.read_json("error");
  EXPECT_EQ(err["field"], "node");
  EXPECT_EQ(err["id"], 1);
  ws.send(R"({"cmd": "set_controller", "patch": {"weights": {"q": -5}}})");
  err = ws.read_json("error");
  EXPECT_EQ(err["field"], "patch.weights.q");
  ws.send("{not json");
  err = ws.read_json("error");
  EXPECT_EQ(err["field"], "");
  ws.send(R"({"cmd": "warp"})");
  EXPECT_EQ(ws.read_json("error")["field"], "cmd");
  std::string m;
  do {
    m = ws.read();
  } while (ws.text());
  EXPECT_NO_THROW(decode_frame(m));
  ws.close();
}

// A plant 20 % longer than the design model (set_plant length_scale) is drawn at
// its own length — the rigid tip at 0.6 m from the axis and 0.6 m up — and a
// spring pull towards where that tip is pulls (almost) nothing; the design
// model's geometry would put the tip 0.1 m away and pull 20 N.
TEST(WsProtocol, ALongerPlantIsDrawnAndPulledAtItsLength) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient ws(s.port, created["ws"].get<std::string>());
  ws.read_json("hello");
  const json layout = ws.read_json("layout");
  EXPECT_EQ(layout["torque_limit"], json::array({20.0}));
  const std::size_t nc = layout["columns"].size(), ifx = index_of(layout["columns"], "live.fx"),
                    ify = index_of(layout["columns"], "live.fy"), ifz = index_of(layout["columns"], "live.fz");
  ws.send(R"({"cmd": "set_plant", "overrides": {"length_scale": 1.2}})");
  EXPECT_EQ(ws.read_json("ack")["result"]["plant_overrides"]["length_scale"], 1.2);
  DecodedFrame f;
  const auto t0 = std::chrono::steady_clock::now();
  bool longer = false;
  while (!longer && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    const std::string m = ws.read();
    if (ws.text()) continue;
    f = decode_frame(m);
    const double* rigid = &f.rigid_poses[4 * 7];
    longer = std::abs(std::hypot(rigid[0], rigid[1]) - 0.6) < 1e-9 && std::abs(rigid[2] - 0.6) < 1e-9;
  }
  ASSERT_TRUE(longer) << "the tip is still drawn at the design model's length";
  const double q = f.state[49];
  ws.send(json{{"cmd", "spring_pull"}, {"node", 5}, {"target", {0.6 * std::cos(q), 0.6 * std::sin(q), 0.6}},
               {"stiffness", 200}, {"damping", 0}}.dump());
  ws.read_json("ack");
  double force = -1;
  const auto t1 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t1 < std::chrono::milliseconds(500)) {
    const std::string m = ws.read();
    if (ws.text()) continue;
    f = decode_frame(m);
    if (f.header.rows == 0) continue;
    const double* row = &f.telemetry[(f.header.rows - 1) * nc];
    force = std::hypot(row[ifx], row[ify], row[ifz]);
  }
  EXPECT_GE(force, 0.0);
  EXPECT_LT(force, 2.0) << "the spring pulls the tip where the design model has it";
  ws.close();
}

TEST(WsProtocol, WatchersSeeTheSameSessionButMayNotCommandIt) {
  TestServer s;
  const json created = create_session(s.port);
  WsClient watcher(s.port, created["watch"].get<std::string>());
  EXPECT_EQ(watcher.read_json("hello")["role"], "watch");
  watcher.send(R"({"id": 3, "cmd": "pause"})");
  const json err = watcher.read_json("error");
  EXPECT_EQ(err["id"], 3);
  EXPECT_NE(err["detail"].get<std::string>().find("control"), std::string::npos);
  const Reply st = request(s.port, http::verb::get, "/api/sessions/" + created["id"].get<std::string>());
  EXPECT_EQ(st.json()["state"], "running");
  EXPECT_EQ(st.json()["clients"], 1);
}

TEST(WsProtocol, RefusesCrossOriginWrongKeyAndUnknownSessions) {
  TestServer s;
  const json created = create_session(s.port);
  const std::string ws = created["ws"], watch = created["watch"];
  EXPECT_EQ(upgrade_status(s.port, ws, {{"Origin", "http://evil.example"}}), 403u);
  EXPECT_EQ(upgrade_status(s.port, watch, {{"Origin", "http://evil.example"}}), 403u);
  EXPECT_EQ(upgrade_status(s.port, watch + "?control=00", {}), 403u);
  EXPECT_EQ(upgrade_status(s.port, "/ws/sessions/nope", {}), 404u);
  EXPECT_EQ(upgrade_status(s.port, "/ws/elsewhere", {}), 404u);
  // The server's own origin is fine.
  EXPECT_EQ(upgrade_status(s.port, ws, {{"Origin", "http://127.0.0.1:" + std::to_string(s.port)}}), 0u);
  EXPECT_EQ(request(s.port, http::verb::get, "/api/health").status, 200u);
}

TEST(WsProtocol, SessionsOverRest) {
  TestServer s;
  const json created = create_session(s.port, {{"speed", 2}});
  const std::string id = created["id"], key = created["control_key"];
  const std::string cmds = "/api/sessions/" + id + "/commands";
  EXPECT_EQ(request(s.port, http::verb::post, cmds, R"({"cmd": "pause"})").status, 403u);  // no key
  const Reply ok = request(s.port, http::verb::post, cmds, R"({"cmd": "pause"})", {{"X-Control-Key", key}});
  EXPECT_EQ(ok.status, 200u) << ok.body;
  EXPECT_EQ(ok.json()["type"], "ack");
  const Reply bad = request(s.port, http::verb::post, cmds, R"({"cmd": "speed", "value": 1e9})", {{"X-Control-Key", key}});
  EXPECT_EQ(bad.status, 400u);
  EXPECT_EQ(bad.json()["field"], "value");
  const Reply st = request(s.port, http::verb::get, "/api/sessions/" + id);
  EXPECT_EQ(st.json()["state"], "paused");
  EXPECT_EQ(st.json()["speed"], 2.0);
  const Reply csv = request(s.port, http::verb::get, "/api/sessions/" + id + "/telemetry?format=csv");
  EXPECT_EQ(csv.status, 200u);
  EXPECT_EQ(csv.body.rfind("t,true.du7", 0), 0u);
  // With units=row the second line is the columns' units (t in s, u̇7 in m/s).
  const Reply with_units = request(s.port, http::verb::get, "/api/sessions/" + id + "/telemetry?format=csv&units=row");
  EXPECT_EQ(with_units.status, 200u);
  EXPECT_EQ(with_units.body.substr(with_units.body.find('\n') + 1).rfind("s,m/s,", 0), 0u);
  const Reply bad_units = request(s.port, http::verb::get, "/api/sessions/" + id + "/telemetry?format=csv&units=yes");
  EXPECT_EQ(bad_units.status, 400u);
  EXPECT_EQ(bad_units.json()["field"], "units");
  EXPECT_EQ(request(s.port, http::verb::get, "/api/sessions").json().size(), 1u);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/sessions", R"({"preset": "nope"})").json()["field"], "body.preset");
  EXPECT_EQ(request(s.port, http::verb::post, "/api/sessions", R"({"speed": "fast"})").json()["field"], "body.speed");
  EXPECT_EQ(request(s.port, http::verb::delete_, "/api/sessions/" + id, "", {{"X-Control-Key", key}}).status, 200u);
  EXPECT_EQ(request(s.port, http::verb::get, "/api/sessions/" + id).status, 404u);
}

}  // namespace test_ws_protocol
