// REST handlers (server/rest_api.h) and static files (server/static_files.h) called
// directly: answers against the model they export, errors naming the parameter,
// path traversal refused, every route in the OpenAPI document.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <fstream>
#include <numbers>

#include "model/linearize.h"
#include "model/mechanism.h"
#include "model/modes.h"
#include "hardware/experiment/experiment.h"
#include "model/json_fields.h"
#include "hardware/experiment/cable/cable_workspace.h"
#include "model/cable_robot.h"
#include "server/protocol.h"
#include "server/rest_api.h"
#include "server/static_files.h"

using namespace flexlab;
using nlohmann::json;

namespace test_rest_api {

const ApiContext kCtx{FLEXLAB_CONFIG_DIR};

HttpReply get(const std::string& target) { return handle_api("GET", target, "", kCtx); }

json body(const HttpReply& r) { return json::parse(r.body); }

TEST(RestApi, HealthVersionAndMechanisms) {
  EXPECT_EQ(body(get("/api/health"))["status"], "ok");
  EXPECT_EQ(body(get("/api/version"))["protocol"], kProtocolVersion);
  const json list = body(get("/api/mechanisms"));
  bool lshape = false;
  for (const auto& m : list) lshape = lshape || (m["name"] == "lshape" && m["states"] == 50 && m["joints"] == 1);
  EXPECT_TRUE(lshape) << list.dump();
  const json one = body(get("/api/mechanisms/lshape"));
  EXPECT_EQ(one["state_labels"].size(), 50u);
  EXPECT_EQ(one["state_labels"][49], "q");
}

TEST(RestApi, LinearizeReturnsTheModelOfTheModelLayer) {
  const HttpReply r = get("/api/linearize?mechanism=lshape&q=90&outputs=q,u19");
  ASSERT_EQ(r.status, 200u) << r.body;
  const json j = body(r);
  const Mechanism m = load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
  const LinearModel lm = linearize(m, Eigen::VectorXd::Constant(1, std::numbers::pi / 2), {"q", "u19"});
  ASSERT_EQ(j["F"].size(), 50u);
  for (int i : {0, 24, 49}) {
    for (int k : {0, 25, 49}) EXPECT_DOUBLE_EQ(j["F"][i][k].get<double>(), lm.F(i, k));
  }
  EXPECT_EQ(j["output_labels"], json({"q", "u19"}));
  const HttpReply csv = get("/api/linearize?mechanism=lshape&q=90&format=csv");
  EXPECT_EQ(csv.content_type.rfind("text/csv", 0), 0u);
  EXPECT_EQ(csv.body.rfind("F,", 0), 0u);
}

TEST(RestApi, ModesAreTheModelLayersModes) {
  const json j = body(get("/api/modes?mechanism=lshape&q=0&count=3"));
  ASSERT_EQ(j["modes"].size(), 3u);
  const Mechanism m = load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
  const std::vector<Mode> modes = modal_analysis(linearize(m, Eigen::VectorXd::Zero(1)));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(j["modes"][i]["frequency_rad_s"].get<double>(), modes[static_cast<std::size_t>(i)].frequency,
                1e-9 * (1 + modes[static_cast<std::size_t>(i)].frequency));
  }
}

// τ → q of a very stiff L-shape (E ×100) at q = 90° is the rigid inverted pendulum
// J Δq̈ = τ + k Δq: G(jω) = −1/(Jω² + k), poles ±√(k/J), with (thin bars, the
// sections' own inertia about their axes added) J = m1 L²/3 + m2 L² + m1 w²/12 +
// m2 (w² + t²)/12 and k = g (m1 L/2 + m2 L); m = ρ w t L, L = 0.5 m, 30 × 10 mm steel.
TEST(RestApi, BodeOfAStiffLShapeIsTheRigidPendulum) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(testing::TempDir()) / "flexlab_bode_config";
  fs::create_directories(dir / "mechanisms");
  json cfg = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
  cfg["materials"]["steel"]["E"] = 2e13;
  std::ofstream(dir / "mechanisms" / "stiff.json") << cfg.dump();
  const ApiContext ctx{dir.string()};
  const HttpReply r = handle_api("GET", "/api/bode?mechanism=stiff&q=90&outputs=q,u25&w_min=10&w_max=20&points=3", "", ctx);
  ASSERT_EQ(r.status, 200u) << r.body;
  const json j = body(r);
  const double L = 0.5, w = 0.03, t = 0.01, mass = 7850 * w * t * L, g = 9.81;
  const double J = mass * L * L / 3 + mass * L * L + mass * w * w / 12 + mass * (w * w + t * t) / 12;
  const double k = g * (mass * L / 2 + mass * L);
  EXPECT_EQ(j["input"], "tau_q");
  ASSERT_EQ(j["outputs"].size(), 2u);
  EXPECT_EQ(j["outputs"][0]["label"], "q");
  for (int i = 0; i < 3; ++i) {
    const double omega = j["omega_rad_s"][i].get<double>();
    EXPECT_NEAR(omega, 10 * std::pow(2.0, i / 2.0), 1e-9);
    const double mag = std::pow(10.0, j["outputs"][0]["magnitude_db"][i].get<double>() / 20);
    EXPECT_NEAR(mag * (J * omega * omega + k), 1.0, 2e-3) << "ω = " << omega;
    EXPECT_NEAR(std::remainder(j["outputs"][0]["phase_deg"][i].get<double>() - 180.0, 360.0), 0.0, 0.1);
  }
  // The pendulum's real pair: the two real poles nearest zero.
  std::vector<double> real_poles;
  for (const auto& p : j["poles"]) {
    if (std::abs(p[1].get<double>()) < 1e-9) real_poles.push_back(p[0].get<double>());
  }
  std::sort(real_poles.begin(), real_poles.end(), [](double a, double b) { return std::abs(a) < std::abs(b); });
  ASSERT_GE(real_poles.size(), 2u);
  EXPECT_NEAR(std::max(real_poles[0], real_poles[1]), std::sqrt(k / J), 1e-3 * std::sqrt(k / J));
  EXPECT_NEAR(std::min(real_poles[0], real_poles[1]), -std::sqrt(k / J), 1e-3 * std::sqrt(k / J));
  EXPECT_EQ(j["poles"].size(), 50u);

  const HttpReply csv = get("/api/bode?mechanism=lshape&q=90&outputs=q,u25&format=csv");
  ASSERT_EQ(csv.status, 200u);
  EXPECT_EQ(csv.body.substr(0, csv.body.find('\n')), "omega_rad_s,q_mag_db,q_phase_deg,u25_mag_db,u25_phase_deg");
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 401);  // header + the default 400 frequencies
}

TEST(RestApi, BadRequestsNameTheParameter) {
  struct Case {
    std::string target;
    unsigned status;
    std::string field;
  };
  const Case cases[] = {
      {"/api/linearize?q=90", 400, "mechanism"},
      {"/api/linearize?mechanism=lshape", 400, "q"},
      {"/api/linearize?mechanism=lshape&q=abc", 400, "q"},
      {"/api/linearize?mechanism=lshape&q=nan", 400, "q"},
      {"/api/linearize?mechanism=lshape&q=1,2", 400, "q"},
      {"/api/linearize?mechanism=lshape&q=90&format=xml", 400, "format"},
      {"/api/linearize?mechanism=lshape&q=90&outputs=u99", 400, "outputs"},
      {"/api/linearize?mechanism=lshape&q=90&colour=red", 400, "colour"},
      {"/api/linearize?mechanism=../../etc/passwd&q=90", 400, "mechanism"},
      {"/api/linearize?mechanism=nosuch&q=90", 404, "mechanism"},
      {"/api/modes?mechanism=lshape&q=0&count=-3", 400, "count"},
      {"/api/modes?mechanism=lshape&q=0&q=1", 400, "q"},
      {"/api/modes?mechanism=lshape&q=%zz", 400, "query"},
      {"/api/bode?mechanism=lshape&q=90&w_min=0", 400, "w_min"},
      {"/api/bode?mechanism=lshape&q=90&w_min=1&w_max=0.5", 400, "w_max"},
      {"/api/bode?mechanism=lshape&q=90&w_max=1e300", 400, "w_max"},
      {"/api/bode?mechanism=lshape&q=90&w_max=inf", 400, "w_max"},
      {"/api/bode?mechanism=lshape&q=90&points=1", 400, "points"},
      {"/api/bode?mechanism=lshape&q=90&points=1000000", 400, "points"},
      {"/api/bode?mechanism=lshape&q=90&points=2.5", 400, "points"},
      {"/api/bode?mechanism=lshape&q=90&input=tau_x", 400, "input"},
      {"/api/bode?mechanism=lshape&q=90&outputs=", 400, "outputs"},
      {"/api/bode?mechanism=lshape&q=90&outputs=u99", 400, "outputs"},
      {"/api/family?mechanism=lshape&q=90&E=0.8,abc", 400, "E"},
      {"/api/family?mechanism=lshape&q=90&rho=50", 400, "rho_scales[0]"},
      {"/api/family?mechanism=lshape&q=90&outputs=u99", 400, "outputs[0]"},
      {"/api/hankel?mechanism=lshape&q=90&order=0", 400, "order"},
      {"/api/hankel?mechanism=lshape&q=90&order=2.5", 400, "order"},
      {"/api/robust?experiment=../../etc/passwd", 400, "experiment"},
      {"/api/robust?experiment=nosuch", 404, "experiment"},  // a well-formed name of nothing
      {"/api/robust", 400, "experiment"},
      {"/api/robust?experiment=fig5_14_robust_step&variant=nosuch", 400, "variant"},
      {"/api/robust?experiment=fig5_14_robust_step&points=1", 400, "points"},
      {"/api/nowhere", 404, "path"},
  };
  for (const Case& c : cases) {
    const HttpReply r = get(c.target);
    EXPECT_EQ(r.status, c.status) << c.target << " → " << r.body;
    const json j = body(r);
    EXPECT_EQ(j["field"], c.field) << c.target << " → " << r.body;
    EXPECT_FALSE(j["detail"].get<std::string>().empty());
  }
  // An unknown output is named with the mechanism's own labels, a hostile one echoed to 64 characters.
  const std::string long_label(5000, 'x');
  const json unknown = body(get("/api/bode?mechanism=lshape&q=90&outputs=" + long_label));
  EXPECT_EQ(unknown["field"], "outputs");
  const std::string detail = unknown["detail"].get<std::string>();
  EXPECT_NE(detail.find("(use u7 … u30, q, du7 … du30, dq)"), std::string::npos) << detail;
  EXPECT_EQ(detail.find(std::string(65, 'x')), std::string::npos) << detail.size();
  EXPECT_EQ(handle_api("POST", "/api/health", "{}", kCtx).status, 405u);
}

TEST(RestApi, FamilyHankelAndRobustDesignRoutes) {
  // The family at E = ρ = 1 only is the nominal Bode of /api/bode; the Hankel route's
  // reduction error lies within its bounds; the robust route is flexlab robust's JSON.
  const json fam = body(get("/api/family?mechanism=lshape&q=90&outputs=q&E=1&rho=1&w_min=1&w_max=100&points=5"));
  const json bode = body(get("/api/bode?mechanism=lshape&q=90&outputs=q&w_min=1&w_max=100&points=5"));
  ASSERT_EQ(fam["members"].size(), 1u);
  for (std::size_t k = 0; k < 5; ++k)
    EXPECT_NEAR(fam["members"][0]["outputs"][0]["magnitude_db"][k].get<double>(),
                bode["outputs"][0]["magnitude_db"][k].get<double>(), 1e-9);
  const json h = body(get("/api/hankel?mechanism=lshape&q=90&order=24&points=50"));
  EXPECT_EQ(h["order"], 24);
  EXPECT_LE(h["error_on_grid"].get<double>(), h["error_upper_bound"].get<double>());
  const HttpReply r = get("/api/robust?experiment=fig5_14_robust_step&variant=ls_nominal&points=20");
  ASSERT_EQ(r.status, 200u) << r.body;
  const json ls = body(r);
  EXPECT_EQ(ls["type"], "hinf_loop_shaping");
  EXPECT_EQ(ls["omega_rad_s"].size(), 20u);
}

TEST(RestApi, EveryRouteIsInTheOpenApiDocument) {
  const json doc = body(get("/api/openapi.json"));
  EXPECT_EQ(doc["openapi"].get<std::string>().rfind("3.", 0), 0u);
  for (const char* p : {"/api/health", "/api/version", "/api/openapi.json", "/api/mechanisms",
                        "/api/mechanisms/{name}", "/api/linearize", "/api/modes", "/api/bode", "/api/family",
                        "/api/hankel", "/api/robust"}) {
    EXPECT_TRUE(doc["paths"].contains(p)) << p;
  }
}

TEST(StaticFiles, ServesInsideTheRootOnly) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(testing::TempDir()) / "flexlab_web";
  fs::create_directories(root / "js");
  std::ofstream(root / "index.html") << "<p>hi</p>";
  std::ofstream(root / "js" / "app.js") << "export {};";
  std::ofstream(root.parent_path() / "secret.txt") << "no";
  const HttpReply index = serve_static(root.string(), "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  bool csp = false;
  for (const auto& [k, v] : index.headers) csp = csp || k == "Content-Security-Policy";
  EXPECT_TRUE(csp);
  EXPECT_EQ(serve_static(root.string(), "/js/app.js").content_type, "text/javascript; charset=utf-8");
  for (const char* bad : {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt", "/js%2f..%2f..%2fsecret.txt",
                          "/..\\secret.txt", "/%00index.html", "/%zz"}) {
    const HttpReply r = serve_static(root.string(), bad);
    EXPECT_EQ(r.status, 400u) << bad << " → " << r.body;
  }
  EXPECT_EQ(serve_static(root.string(), "/missing.js").status, 404u);
}

// The preset list names every run the way prepare_experiment labels them: each
// listed label builds (checked on the presets with variants, "+" included).
TEST(RestApi, ExperimentPresetsListRunsThatBuild) {
  const json list = body(get("/api/experiments"));
  std::map<std::string, json> by_name;
  for (const auto& e : list) {
    EXPECT_FALSE(e.contains("error")) << e.dump();
    by_name[e["name"]] = e;
  }
  ASSERT_TRUE(by_name.count("live_lshape"));
  EXPECT_EQ(by_name["live_lshape"]["runs"], json::array({"nonlinear"}));
  EXPECT_EQ(by_name["fig4_9_mpc_vs_pid"]["runs"].size(), 3u);
  // The cable robot's too: variants × its plants (rigid, elastic), and its default plant.
  EXPECT_EQ(by_name["fig7_3_circle"]["runs"].size(), 8u);
  EXPECT_EQ(by_name["fig7_3_circle"]["runs"][1], "lqr_elastic");
  EXPECT_EQ(by_name["live_feriba3"]["runs"], json::array({"elastic"}));
  for (const char* name : {"fig4_9_mpc_vs_pid", "fig4_8_mpc_modulus", "fig7_3_circle"}) {
    const json config = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/" + name + ".json");
    for (const auto& label : by_name[name]["runs"]) {
      RunOptions o;
      o.only_run = label.get<std::string>();
      EXPECT_NO_THROW(prepare_experiment(config, FLEXLAB_CONFIG_DIR, o)) << name << " " << label;
    }
  }
  EXPECT_EQ(get("/api/experiments?x=1").status, 400u);
}

TEST(RestApi, OneExperimentIsItsFileAsStored) {
  // The preset's JSON as the file holds it (a client changes it and posts it to /api/runs).
  const json file = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig3_2_lqr_step.json");
  const HttpReply r = get("/api/experiments/fig3_2_lqr_step");
  ASSERT_EQ(r.status, 200u) << r.body;
  EXPECT_EQ(body(r), file);
  const HttpReply missing = get("/api/experiments/no_such_experiment");
  EXPECT_EQ(missing.status, 404u);
  EXPECT_EQ(body(missing)["field"], "name");
  for (const char* bad : {"/api/experiments/..%2Fmechanisms%2Flshape", "/api/experiments/a%00b", "/api/experiments/%zz"}) {
    const HttpReply b = get(bad);
    EXPECT_EQ(b.status, 400u) << bad << " " << b.body;
    EXPECT_EQ(body(b)["field"], "name") << bad;
  }
  EXPECT_EQ(get("/api/experiments/fig3_2_lqr_step?x=1").status, 400u);
  EXPECT_EQ(handle_api("POST", "/api/experiments/fig3_2_lqr_step", "{}", kCtx).status, 405u);
}

TEST(RestApi, CableWorkspaceIsTheHardwareLayersMap) {
  // The REST map is wrench_feasible_workspace's, read back cell by cell; bad
  // parameters name themselves.
  const HttpReply r = get("/api/robots/feriba3/workspace?theta=10&wrench=0.5,0.5,0.005&grid=9");
  ASSERT_EQ(r.status, 200u) << r.body;
  const json j = body(r);
  const CableRobot robot = load_cable_robot(std::string(FLEXLAB_CONFIG_DIR) + "/robots/feriba3.json");
  WorkspaceGrid g;
  g.lo = robot.frame_min;
  g.hi = robot.frame_max;
  g.nx = g.ny = 9;
  g.theta = 10 * std::numbers::pi / 180;
  const WorkspaceMap m =
      wrench_feasible_workspace(robot, g, Eigen::Vector3d(0.5, 0.5, 0.005), {robot.tension_min, robot.tension_max});
  ASSERT_EQ(j["margin"].size(), 9u);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 9; ++x) {
      const json& v = j["margin"][y][x];
      if (std::isnan(m.margin(y, x))) {
        EXPECT_TRUE(v.is_null());
      } else {
        EXPECT_NEAR(v.get<double>(), m.margin(y, x), 1e-12);
      }
    }
  }
  EXPECT_EQ(j["feasible_cells"].get<long>(), m.feasible_cells);
  EXPECT_GT(m.feasible_cells, 0);
  for (const auto& [target, param] : std::vector<std::pair<std::string, std::string>>{
           {"/api/robots/feriba3/workspace?grid=1000", "grid"},
           {"/api/robots/feriba3/workspace?wrench=1,2", "wrench"},
           {"/api/robots/feriba3/workspace?theta=abc", "theta"},
           {"/api/robots/feriba3/workspace?colour=red", "colour"},
           {"/api/robots/nope/workspace", "robot"},
           {"/api/robots/..%2Fx/workspace", "robot"}}) {
    const HttpReply bad = get(target);
    EXPECT_EQ(bad.status, std::string(target).find("nope") != std::string::npos ? 404u : 400u) << target << " " << bad.body;
    EXPECT_EQ(body(bad).value("field", ""), param) << target << " " << bad.body;
  }
}

}  // namespace test_rest_api
