// A live session of the cable robot (preset live_feriba3): the layout describes the
// robot (system cable_robot, its pulleys and path), the disc follows the repeating
// path, a spring pull on node 1 (the disc) moves it off the path against the LQR, a
// weight patch is designed and taken, and what the cable robot cannot do yet (a
// plant change, a node other than the disc) is refused with its field named while
// the run goes on.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "model/json_fields.h"
#include "server/live_session.h"
#include "tests/server/live_session_helpers.h"
#include "server/session_command.h"

using namespace flexlab;
using nlohmann::json;
using flexlab::session_test::column;
using flexlab::session_test::options;
using flexlab::session_test::run;
using namespace std::chrono_literals;

namespace test_cable_session {

SessionSource cable_preset() {
  return {json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_feriba3.json"), "live_feriba3", ""};
}

// The newest row of the ring.
std::vector<double> latest_row(const LiveSession& s) {
  const auto ring = s.current()->ring;
  std::vector<double> out;
  Eigen::VectorXd x;
  ring->read(ring->next_seq() - 1, 1, out, x);
  return out;
}

// Waits until simulated time passes t [s].
void wait_until(const LiveSession& s, const std::string& t_col, double t) {
  for (int i = 0; i < 2000; ++i) {
    const auto row = latest_row(s);
    if (!row.empty() && row[column(s, t_col)] >= t) return;
    std::this_thread::sleep_for(5ms);
  }
  ADD_FAILURE() << "the session did not reach t = " << t;
}

TEST(CableSession, LayoutDescribesTheRobotAndTheDiscFollowsThePath) {
  LiveSession s("c1", cable_preset(), options(4.0));
  const json& l = s.current()->layout;
  EXPECT_EQ(l["system"], "cable_robot");
  EXPECT_FALSE(l.contains("scene"));
  EXPECT_EQ(l["cable"]["pulleys"].size(), 4u);
  EXPECT_EQ(l["cable"]["tension_min"].get<double>(), 0.5);
  EXPECT_GE(l["cable"]["path"].size(), 100u);
  EXPECT_EQ(l["state_labels"][0], "x");
  EXPECT_EQ(s.limits().num_nodes, 1);
  EXPECT_EQ(s.limits().reference_size, 9);
  wait_until(s, "t", 3.0);  // out on the circle
  const auto row = latest_row(s);
  const double ex = row[column(s, "true.x")] - row[column(s, "ref.0")];
  const double ey = row[column(s, "true.y")] - row[column(s, "ref.1")];
  EXPECT_LT(std::hypot(ex, ey), 1e-3) << "the disc is off its path";
  EXPECT_GT(std::hypot(row[column(s, "ref.0")], row[column(s, "ref.1")]), 0.05);  // and the path moved it
  for (int i = 1; i <= 4; ++i) {
    const double T = row[column(s, "ctrl.T" + std::to_string(i))];
    EXPECT_GE(T, 0.5 - 1e-9);
    EXPECT_LE(T, 3.5 + 1e-9);
  }
  EXPECT_EQ(s.status()["state"], "running");
}

TEST(CableSession, PullsPatchesAndRefusals) {
  LiveSession s("c2", cable_preset(), options(2.0));
  wait_until(s, "t", 0.5);
  // A weight patch: designed and taken (the ack echoes the spec in force).
  const json ack = run(s, R"({"cmd":"set_controller","patch":{"Q":[1e6,1e6,1800,1600,1600,3]}})");
  EXPECT_EQ(ack["controller"]["Q"][0].get<double>(), 1e6);
  // Refused, naming the field; the run goes on.
  auto refused = [&](const std::string& cmd, const std::string& field) {
    try {
      run(s, cmd);
      ADD_FAILURE() << "accepted: " << cmd;
    } catch (const CommandError& e) {
      EXPECT_EQ(e.field, field) << e.detail;
    }
  };
  refused(R"({"cmd":"set_controller","patch":{"Q":[1,2]}})", "patch.Q");
  refused(R"({"cmd":"set_controller","patch":{"tension":{"method":"fastest"}}})", "patch.tension.method");
  refused(R"({"cmd":"set_plant","overrides":{"E_scale":1.1}})", "overrides");
  // A patch naming another type replaces the spec (retune's rule, the cable robot's too:
  // one route), so the feed-forward law is taken without the LQR's Q and L; and back.
  const json ff = run(s, R"({"cmd":"set_controller","patch":{"type":"cable_feedforward","tension":{"method":"closed_form"}}})");
  EXPECT_EQ(ff["controller"]["type"], "cable_feedforward");
  EXPECT_FALSE(ff["controller"].contains("Q")) << ff.dump();
  const json lqr = run(s, R"({"cmd":"set_controller","patch":{"type":"cable_lqr","Q":[1e6,1e6,1800,1600,1600,3],"L":[1,1,1],"discrete":true}})");
  EXPECT_EQ(lqr["controller"]["type"], "cable_lqr");
  EXPECT_FALSE(lqr["controller"].contains("tension")) << "replaced, not merged: " << lqr.dump();
  refused(R"({"cmd":"spring_pull","node":2,"target":[0.1,0,0],"stiffness":10,"damping":1})", "node");
  // A pull on the disc towards a point 8 cm away from the path moves it off the path.
  const auto before = latest_row(s);
  const double x0 = before[column(s, "true.x")], y0 = before[column(s, "true.y")];
  run(s, R"({"cmd":"spring_pull","node":1,"target":[)" + std::to_string(x0) + "," + std::to_string(y0 + 0.08) +
             R"(,0],"stiffness":30,"damping":0.5})");
  wait_until(s, "t", before[column(s, "t")] + 0.5);
  const auto pulled = latest_row(s);
  const double off = pulled[column(s, "true.y")] - pulled[column(s, "ref.1")];
  EXPECT_GT(off, 1e-3) << "the pull did not move the disc off its path";
  EXPECT_GT(pulled[column(s, "live.fy")], 0.1);
  run(s, R"({"cmd":"release"})");
  EXPECT_EQ(s.status()["state"], "running") << s.status()["error"];
}

TEST(CableSession, SwitchingControllersLiveKeepsTheDiscOnItsPath) {
  // A new controller takes over the old one's estimate (pose and velocity): weights,
  // the tension method and back, each followed by a second of tracking.
  LiveSession s("c3", cable_preset(), options(4.0));
  wait_until(s, "t", 3.0);
  double t = 3.0;
  for (const char* patch : {R"({"Q":[2.5e6,2.5e6,1800,1600,1600,3]})", R"({"L":[2,2,2]})",
                            R"({"tension":{"method":"minimum_norm"}})", R"({"tension":{"method":"max_margin"}})",
                            R"({"tension":{"method":"closed_form"}})"}) {
    run(s, std::string(R"({"cmd":"set_controller","patch":)") + patch + "}");
    t += 1.0;
    wait_until(s, "t", t);
    ASSERT_EQ(s.status()["state"], "running") << patch << ": " << s.status()["error"];
    const auto row = latest_row(s);
    const double e = std::hypot(row[column(s, "true.x")] - row[column(s, "ref.0")],
                                row[column(s, "true.y")] - row[column(s, "ref.1")]);
    EXPECT_LT(e, 1e-3) << patch;
    EXPECT_LT(std::abs(row[column(s, "true.theta")] - row[column(s, "ref.2")]), 0.02) << patch;
  }
}

}  // namespace test_cable_session
