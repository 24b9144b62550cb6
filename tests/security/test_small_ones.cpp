// Hardening item 7, the smaller ones: commands checked against the run that will
// execute them; ?token= only where the docs say (the WebSocket); status.json
// rewritten after a restart; one rule for unknown fields; errors that name the right
// field with short numbers; a malformed or repeated Sec-WebSocket-Key refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../server/test_client.h"
#include "server_process.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_small_ones {

json fig3_2(double duration) {
  std::ifstream in(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig3_2_lqr_step.json");
  json e = json::parse(in, nullptr, true, true);
  e["scenario"]["duration"] = duration;
  return e;
}

TEST(SecuritySmallOnes, CommandsRightAfterAPresetAreCheckedAgainstTheNewRun) {
  ServerProcess srv({});
  const unsigned short port = srv.port();
  const json s = json::parse(http_raw(port, "POST", "/api/sessions", "{}").body);
  WsClient ws(port, s["ws"].get<std::string>());
  ws.read_json("layout");
  // The preset is built on the compute pool while the next commands arrive: they were
  // parsed against the L-shape (5 nodes, one reference) and acked, then the cable run faulted.
  ws.send(R"({"id": 1, "cmd": "preset", "name": "live_feriba3"})");
  ws.send(R"({"id": 2, "cmd": "spring_pull", "node": 5, "target": [0, 0, 0], "stiffness": 10})");
  ws.send(R"({"id": 3, "cmd": "set_reference", "value": [1.6]})");
  std::map<long long, json> answers;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (answers.size() < 3 && std::chrono::steady_clock::now() < until) {
    const auto got = ws.read_for(std::chrono::seconds(10));
    if (!got) break;
    const std::string& m = *got;
    if (!ws.text()) continue;
    const json j = json::parse(m);
    if ((j["type"] == "ack" || j["type"] == "error") && j.contains("id")) answers[j["id"]] = j;
  }
  ASSERT_EQ(answers.size(), 3u);
  EXPECT_EQ(answers[1]["type"], "ack") << answers[1];
  EXPECT_EQ(answers[2]["type"], "error") << answers[2];
  EXPECT_EQ(answers[2]["field"], "node") << answers[2];
  EXPECT_EQ(answers[3]["type"], "error") << answers[3];
  EXPECT_EQ(answers[3]["field"], "value") << answers[3];
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const json st = json::parse(http_raw(port, "GET", "/api/sessions/" + s["id"].get<std::string>()).body);
  EXPECT_EQ(st["state"], "running") << st["error"];
  EXPECT_EQ(st["preset"], "live_feriba3");
}

TEST(SecuritySmallOnes, TheTokenTravelsAsTheDocsSay) {
  const std::string token = "0123456789abcdef0123456789abcdef";
  ServerProcess srv({"--token", token});
  const unsigned short port = srv.port();
  // REST: the header only (a token in a URL ends up in logs and histories).
  EXPECT_EQ(http_raw(port, "POST", "/api/sessions?token=" + token, "{}").status, 401);
  const RawReply ok = http_raw(port, "POST", "/api/sessions", "{}", "Authorization: Bearer " + token + "\r\n");
  ASSERT_EQ(ok.status, 201) << ok.body;
  // The WebSocket: the query too (browsers cannot set headers on a WebSocket).
  const std::string ws = json::parse(ok.body)["ws"];
  EXPECT_EQ(status_of(raw_exchange(port, upgrade_request(ws, port))), 401);
  EXPECT_EQ(status_of(raw_exchange(port, upgrade_request(ws + "&token=" + token, port))), 101);
}

TEST(SecuritySmallOnes, AFailedRunsStatusFileSaysSoAfterARestart) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("flexlab_restart_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::string id;
  {
    ServerProcess srv({"--results", dir.string()});
    const RawReply r = http_raw(srv.port(), "POST", "/api/runs", fig3_2(100).dump());
    ASSERT_EQ(r.status, 202) << r.body;
    id = json::parse(r.body)["id"];
    for (int i = 0; i < 100; ++i) {
      if (json::parse(http_raw(srv.port(), "GET", "/api/runs/" + id).body)["state"] == "running") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(srv.pid(), SIGKILL);  // no chance to write anything
  }
  const json before = json::parse(std::ifstream(dir / id / "status.json"));
  EXPECT_EQ(before["state"], "running");  // what the killed server left
  ServerProcess srv({"--results", dir.string()});
  const json api = json::parse(http_raw(srv.port(), "GET", "/api/runs/" + id).body);
  EXPECT_EQ(api["state"], "failed");
  const json file = json::parse(std::ifstream(dir / id / "status.json"));
  EXPECT_EQ(file["state"], "failed");
  EXPECT_EQ(file["error"], api["error"]);
  fs::remove_all(dir);
}

TEST(SecuritySmallOnes, OneRuleForUnknownFieldsAndErrorsNameTheirField) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("flexlab_fields_" + std::to_string(::getpid()));
  ServerProcess srv({"--results", dir.string()});
  const unsigned short port = srv.port();
  const auto refused = [&](const json& experiment, std::size_t longest = 400) {
    const RawReply runs = http_raw(port, "POST", "/api/runs", experiment.dump());
    const RawReply sessions = http_raw(port, "POST", "/api/sessions", json{{"experiment", experiment}}.dump());
    EXPECT_EQ(runs.status, 400) << runs.body;
    EXPECT_EQ(sessions.status, 400) << sessions.body;
    const std::string a = json::parse(runs.body)["field"], b = json::parse(sessions.body)["field"];
    EXPECT_EQ("body." + a, b);  // the same field, as each route names its body
    EXPECT_LT(runs.body.size(), longest) << runs.body;  // no 300-digit numbers
    return a;
  };
  json e = fig3_2(1);
  e["bogus"] = 1;
  EXPECT_EQ(refused(e), "experiment.bogus");
  e = fig3_2(1);
  e["scenario"]["Ts"] = 1e300;
  EXPECT_EQ(refused(e), "experiment.scenario.Ts");
  e = fig3_2(1);
  e["q0_deg"] = {1e300};
  EXPECT_EQ(refused(e), "experiment.q0_deg");
  e = fig3_2(1);
  e["torque_limit"] = -1e300;
  EXPECT_EQ(refused(e), "experiment.torque_limit");
  e = fig3_2(1);
  e["plants"] = json::array();
  for (int i = 0; i < 1000; ++i) e["plants"].push_back("nonlinear");
  EXPECT_EQ(refused(e), "experiment.plants[1]");
  e = fig3_2(1);
  e["variants"] = json::array();
  for (int i = 0; i < 10000; ++i) e["variants"].push_back({{"label", "v" + std::to_string(i)}});
  EXPECT_EQ(refused(e), "experiment.variants");
  e = fig3_2(1);
  e["variants"] = {{{"label", "../x"}}};
  EXPECT_EQ(refused(e), "experiment.variants[0].label");
  // A sensor: its keys are checked and one state measured twice is refused there (the
  // fuzzer found the second one answering with SimRig's own "sim_rig.sensors[1].label").
  e = fig3_2(1);
  e["sensors"] = {{{"state", "q"}}, {{"state", "u19"}, {"quantntum", 1e-3}}};
  EXPECT_EQ(refused(e), "experiment.sensors[1].quantntum");
  e = fig3_2(1);
  e["sensors"] = {{{"state", "q"}}, {{"state", "q"}, {"quantum", 1e-3}}};
  EXPECT_EQ(refused(e), "experiment.sensors[1]");
  // The integrator's fields: each out-of-range value is refused at its own field.
  const std::vector<std::pair<json, std::string>> solvers = {
      {{{"method", "rk4"}}, "method"},       {{{"step", 1e300}}, "step"},
      {{{"step", 0.0}}, "step"},             {{{"rate_step", -1.0}}, "rate_step"},
      {{{"max_halvings", 7}}, "max_halvings"}, {{{"max_halvings", 1.5}}, "max_halvings"},
      {{{"rtol", 1.0}}, "rtol"},             {{{"atol_position", "x"}}, "atol_position"},
      {{{"max_step", -1.0}}, "max_step"},    {{{"stepp", 1e-3}}, "stepp"}};
  for (const auto& [solver, field] : solvers) {
    e = fig3_2(1);
    e["solver"] = solver;
    EXPECT_EQ(refused(e), "experiment.solver." + field) << solver.dump();
  }
  // An observer whose Riccati equation has no acceptable solution (found by the fuzzer:
  // fig2_6's process_noise 100 → 101) is refused at the observer, not as a 500.
  std::ifstream in(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig2_6_observer.json");
  e = json::parse(in);
  e["observer"]["process_noise"] = 101.0;
  EXPECT_EQ(refused(e, 1000), "experiment.observer");  // (the solver's whole diagnosis)
  // Measurement variances 24 decades apart (1e10 and 1e-14: found by the fuzzer) make no
  // positive definite Rn to a tolerance: refused at measurement_noise, not as a 500.
  e = json::parse(std::ifstream(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig2_6_observer.json"));
  e["observer"]["measurement_noise"] = {1e10, 1e-14};
  EXPECT_EQ(refused(e, 1000), "experiment.observer.measurement_noise");
  // The discrete filter's fields, in the experiment and in a variant's patch.
  const json f26 = json::parse(std::ifstream(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig2_6_observer.json"));
  const std::vector<std::pair<json, std::string>> observers = {
      {{{"type", "luenberger"}}, "type"},       {{{"modal_noise", -1.0}}, "modal_noise"},
      {{{"type", "discrete_kalman"}, {"modal_noise", "x"}}, "modal_noise"},
      {{{"type", "discrete_kalman"}, {"modal_noise", 1e7}}, "modal_noise"},
      {{{"modal_noise", 1.0}}, "modal_noise"},  // the continuous observer has none
      {{{"gain", 1.0}}, "gain"}};
  for (const auto& [patch, field] : observers) {
    e = f26;
    e["observer"].merge_patch(patch);
    EXPECT_EQ(refused(e, 1000), "experiment.observer." + field) << patch.dump();
    if (field == "modal_noise" && patch["modal_noise"] == 1.0) continue;  // variant 2 is a discrete filter
    e = f26;
    e["variants"][2]["observer"].merge_patch(patch);
    if (patch.contains("type") && patch["type"] == "discrete_kalman") e["variants"][2]["observer"].erase("type");
    // (a session builds its first run only, so only the runs route sees variant 2)
    const RawReply run = http_raw(port, "POST", "/api/runs", e.dump());
    EXPECT_EQ(run.status, 400) << run.body;
    EXPECT_EQ(json::parse(run.body).value("field", ""), "experiment.variants[2].observer." + field) << patch.dump();
  }
  e = fig3_2(1);
  e["variants"] = json::array({{{"label", "a"}, {"observer", {{"type", "discrete_kalman"}}}}});
  EXPECT_EQ(refused(e), "experiment.variants[0].observer");
  fs::remove_all(dir);
}

TEST(SecuritySmallOnes, AMalformedOrRepeatedWebSocketKeyIsRefused) {
  ServerProcess srv({});
  const unsigned short port = srv.port();
  const std::string ws = json::parse(http_raw(port, "POST", "/api/sessions", "{}").body)["watch"];
  const auto upgrade = [&](const std::string& key_lines) {
    const std::string req = "GET " + ws + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                            "\r\nConnection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: 13\r\n" +
                            key_lines + "\r\n";
    return status_of(raw_exchange(port, req));
  };
  EXPECT_EQ(upgrade("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"), 101);
  EXPECT_EQ(upgrade("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Key: AAAAAAAAAAAAAAAAAAAAAA==\r\n"), 400);
  EXPECT_EQ(upgrade("Sec-WebSocket-Key: x\r\n"), 400);
  EXPECT_EQ(upgrade("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ\r\n"), 400);  // not padded
  EXPECT_EQ(upgrade("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZR==\r\n"), 400);  // not 16 bytes exactly
  EXPECT_EQ(upgrade("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZ!==\r\n"), 400);
  EXPECT_EQ(upgrade(""), 400);
  EXPECT_TRUE(srv.alive());
}

}  // namespace test_small_ones
