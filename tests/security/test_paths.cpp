// Hardening item 3: POST /api/sessions with {"experiment": {"mechanism":
// "../../../../tmp/x.json"}} opened and parsed a file outside config/ (400
// "mechanism.materials: missing"; a directory gave 500 "Is a directory"): file
// existence leaked. One confinement function (model/config_files.h) for every path a
// client can name, used by REST, WebSocket and CLI alike; errors never print a path
// of the machine.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "model/config_files.h"
#include "server_process.h"

using namespace flexlab;
using namespace flexlab::test;
using nlohmann::json;

namespace test_paths {

json lshape_experiment(const std::string& mechanism) {
  return {{"name", "probe"}, {"mechanism", mechanism}, {"q0_deg", 90},
          {"controller", {{"type", "open_loop"}}}, {"scenario", {{"duration", 0.01}, {"Ts", 0.001}}}};
}

TEST(SecurityPaths, NoClientNamedPathLeavesConfig) {
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("flexlab_probe_" + std::to_string(::getpid()));
  fs::create_directories(tmp / "dir.json");
  std::ofstream(tmp / "x.json") << "{}";
  const std::string abs = fs::absolute(FLEXLAB_CONFIG_DIR).string();
  const std::string results = (tmp / "results").string();
  ServerProcess srv({"--results", results});
  const unsigned short port = srv.port();
  const std::string rel = "../../../../../../../../.." + (tmp / "x.json").string();
  const std::string reldir = "../../../../../../../../.." + (tmp / "dir.json").string();
  const std::string probes[] = {rel, reldir, (tmp / "x.json").string(), "mechanisms/../../x.json",
                                "mechanisms/lshape.json/..", "mechanisms/%2e%2e.json", "mechanisms/.json"};
  for (const std::string& m : probes) {
    // A file that exists and one that does not must look the same from outside: the
    // reply for the probe equals the reply for the same probe naming a missing file.
    std::string missing = m;
    for (const std::string& f : {std::string("x.json"), std::string("dir.json")}) {
      if (const auto at = missing.find(f); at != std::string::npos) missing.replace(at, f.size(), "nothere.json");
    }
    for (const std::string& route : {std::string("/api/sessions"), std::string("/api/runs")}) {
      const auto body = [&](const std::string& mech) {
        return route == "/api/sessions" ? json{{"experiment", lshape_experiment(mech)}} : lshape_experiment(mech);
      };
      const RawReply r = http_raw(port, "POST", route, body(m).dump());
      EXPECT_EQ(r.status, 400) << route << " " << m << ": " << r.body;
      const json e = json::parse(r.body);
      EXPECT_NE(e["field"].get<std::string>().find("experiment.mechanism"), std::string::npos) << r.body;
      EXPECT_EQ(r.body.find("materials"), std::string::npos) << "the file was parsed: " << r.body;
      EXPECT_EQ(r.body.find("irectory"), std::string::npos) << r.body;
      EXPECT_EQ(r.body.find(abs), std::string::npos) << "a machine path: " << r.body;
      // (the detail may echo what the client sent; what follows ", got" is that)
      const auto gist = [](const std::string& b) {
        const json j = json::parse(b);
        const std::string d = j["detail"];
        return std::to_string(j.size()) + j["field"].get<std::string>() + d.substr(0, d.find(", got"));
      };
      const RawReply other = http_raw(port, "POST", route, body(missing).dump());
      EXPECT_EQ(other.status, r.status);
      const std::string same = gist(other.body);
      EXPECT_EQ(gist(r.body), same) << "existence leaks: " << m;
    }
  }
  // A robot, a preset, a mechanism or experiment in a query, a preset command: the same gate.
  const RawReply robot = http_raw(port, "POST", "/api/runs",
                                  json{{"name", "p"}, {"robot", "robots/../../" + rel}, {"scenario", json::object()}}.dump());
  EXPECT_EQ(robot.status, 400) << robot.body;
  EXPECT_EQ(json::parse(robot.body)["field"], "experiment.robot");
  EXPECT_EQ(http_raw(port, "POST", "/api/sessions", json{{"preset", "../experiments/live_lshape"}}.dump()).status, 400);
  EXPECT_EQ(http_raw(port, "GET", "/api/robust?experiment=..%2Fx").status, 400);
  EXPECT_EQ(http_raw(port, "GET", "/api/mechanisms/..%2Fmechanisms%2Flshape").status, 400);
  EXPECT_EQ(http_raw(port, "GET", "/api/robots/..%2Frobots%2Fferiba3/workspace").status, 400);
  const RawReply nope = http_raw(port, "GET", "/api/modes?mechanism=nope&q=0");
  EXPECT_EQ(nope.status, 404);  // a well-formed name of nothing
  EXPECT_EQ(nope.body.find(abs), std::string::npos) << nope.body;
  const RawReply s = http_raw(port, "POST", "/api/sessions", "{}");
  ASSERT_EQ(s.status, 201);
  const json sj = json::parse(s.body);
  const RawReply pr = http_raw(port, "POST", "/api/sessions/" + sj["id"].get<std::string>() + "/commands",
                               json{{"cmd", "preset"}, {"name", "..%2Fx"}}.dump(),
                               "X-Control-Key: " + sj["control_key"].get<std::string>() + "\r\n");
  EXPECT_EQ(pr.status, 400) << pr.body;
  // Lab sheets: the route and the lab command go through the same gate; the loop route
  // takes no query parameter but control.
  EXPECT_EQ(http_raw(port, "GET", "/api/labs/..%2Fexperiments%2Flive_lshape").status, 400);
  const RawReply nolab = http_raw(port, "GET", "/api/labs/nope");
  EXPECT_EQ(nolab.status, 404);
  EXPECT_EQ(nolab.body.find(abs), std::string::npos) << nolab.body;
  for (const json& name : {json("../experiments/live_lshape"), json(std::string(5000, 'a')), json(7), json("a/b")}) {
    const RawReply lr = http_raw(port, "POST", "/api/sessions/" + sj["id"].get<std::string>() + "/commands",
                                 json{{"cmd", "lab"}, {"name", name}}.dump(),
                                 "X-Control-Key: " + sj["control_key"].get<std::string>() + "\r\n");
    EXPECT_EQ(lr.status, 400) << lr.body;
    EXPECT_EQ(json::parse(lr.body)["field"], "name") << lr.body;
    EXPECT_EQ(lr.body.find(abs), std::string::npos) << lr.body;
  }
  EXPECT_EQ(http_raw(port, "GET", "/api/sessions/" + sj["id"].get<std::string>() + "/loop?x=1").status, 400);
  EXPECT_EQ(http_raw(port, "GET", "/api/sessions/" + sj["id"].get<std::string>() + "/loop").status, 200);
  EXPECT_TRUE(srv.alive());
  fs::remove_all(tmp);
}

TEST(SecurityPaths, TheGateAsAFunction) {
  const std::string dir = FLEXLAB_CONFIG_DIR;
  EXPECT_NO_THROW(config_reference(dir, "mechanisms", "mechanisms/lshape.json", "m"));
  EXPECT_NO_THROW(config_file(dir, "experiments", "live_lshape", "e"));
  for (const char* bad : {"../x", "a/b", "", ".", "..", "lshape.json", "lsh ape", "x\xff", "/etc/passwd"}) {
    EXPECT_THROW(config_file(dir, "mechanisms", bad, "m"), std::invalid_argument) << bad;
  }
  EXPECT_THROW(config_file(dir, "mechanisms", "nope", "m"), ConfigNotFound);
  for (const char* bad : {"mechanisms/../robots/feriba3.json", "robots/feriba3.json", "mechanisms/lshape",
                          "mechanisms/lshape.json.json", "/abs/mechanisms/lshape.json", "mechanisms//lshape.json"}) {
    EXPECT_THROW(config_reference(dir, "mechanisms", bad, "m"), std::invalid_argument) << bad;
  }
  try {
    config_file(dir, "mechanisms", "nope", "experiment.mechanism");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "experiment.mechanism: no mechanisms/nope.json");
  }
  // A well-formed name whose file is a symbolic link out of the folder: refused like a
  // missing one (a config folder a lab shares may hold anything).
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("flexlab_links_" + std::to_string(::getpid()));
  fs::create_directories(tmp / "config" / "mechanisms");
  std::ofstream(tmp / "outside.json") << "{}";
  fs::create_symlink(tmp / "outside.json", tmp / "config" / "mechanisms" / "evil.json");
  fs::copy_file(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json", tmp / "config" / "mechanisms" / "ok.json");
  EXPECT_THROW(config_file((tmp / "config").string(), "mechanisms", "evil", "m"), ConfigNotFound);
  EXPECT_NO_THROW(config_file((tmp / "config").string(), "mechanisms", "ok", "m"));
  fs::remove_all(tmp);
  EXPECT_TRUE(file_name_safe("E+30_nonlinear"));
  EXPECT_TRUE(file_name_safe("fig3_2"));
  EXPECT_FALSE(file_name_safe(".."));
  EXPECT_FALSE(file_name_safe("../x"));
  EXPECT_FALSE(file_name_safe("a/b"));
  EXPECT_FALSE(file_name_safe(""));
}

}  // namespace test_paths
