// Live sessions without the network: a session runs its Loop at wall-clock pace,
// every period reaches the telemetry ring in order, and commands change the run
// the way they say — a new reference moves q there, a tip force shows in live.*
// and bends the arm, pause/step/resume/speed/reset act on the pacing, and a bad
// command is refused with its field named while the run goes on.
#include <gtest/gtest.h>

#include <mutex>

#include <atomic>

#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <thread>

#include "model/json_fields.h"
#include "model/node_poses.h"
#include "server/live_session.h"
#include "tests/server/live_session_helpers.h"
#include "server/protocol.h"
#include "server/session_manager.h"

using namespace flexlab;
using nlohmann::json;
using flexlab::session_test::column;
using flexlab::session_test::options;
using flexlab::session_test::run;
using namespace std::chrono_literals;

namespace test_live_session {

SessionSource live_preset() {
  return {json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json"), "live_lshape", ""};
}

// Every row from seq `from` on, waiting until at least `rows` are there.
std::vector<double> rows_from(const LiveSession& s, std::uint64_t from, std::size_t rows, std::uint64_t* first = nullptr) {
  std::vector<double> out;
  Eigen::VectorXd x;
  for (int i = 0; i < 400; ++i) {
    const auto r = s.current()->ring->read(from, rows, out, x);
    if (first) *first = r.first_seq;
    if (r.rows >= rows) return out;
    std::this_thread::sleep_for(10ms);
  }
  ADD_FAILURE() << "the session did not produce " << rows << " rows";
  return out;
}

TEST(LiveSession, ASimulatedSessionRunsAWakeUpsPeriodsBackToBackAndKeepsPace) {
  // wake_every = 20 ms: the session sleeps once per 20 ms of wall time and then runs
  // the 20 periods due until the next wake-up at once. Seen from outside: the ring's
  // lead over the wall clock saws by about 20 ms (not by one period), while the pace
  // over the second stays 1×.
  LiveSessionOptions o = options();
  o.wake_every = 0.02;
  LiveSession s("tw", live_preset(), o);
  const auto ring = s.current()->ring;
  std::this_thread::sleep_for(200ms);  // past the start
  const auto w0 = std::chrono::steady_clock::now();
  const std::uint64_t n0 = ring->next_seq();
  double lo = 1e9, hi = -1e9, wall = 0;
  std::uint64_t n = n0;
  while (wall < 1.0) {
    std::this_thread::sleep_for(500us);
    n = ring->next_seq();
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double lead = 1e-3 * static_cast<double>(n - n0) - wall;  // [s], up to a constant
    lo = std::min(lo, lead);
    hi = std::max(hi, lead);
  }
  std::printf("wake-up every 20 ms: the lead over the wall clock spans %.1f ms; pace %.3f\n", 1e3 * (hi - lo),
              1e-3 * static_cast<double>(n - n0) / wall);
  EXPECT_GT(hi - lo, 0.015);
  EXPECT_NEAR(1e-3 * static_cast<double>(n - n0) / wall, 1.0, 0.05);
  // The status counts both: every period paced, and the sleeps (about one per 20).
  const nlohmann::json timing = s.status()["timing"];
  const double periods = timing["periods"].get<double>(), wakeups = timing["wakeups"].get<double>();
  EXPECT_GT(periods, 1000);
  EXPECT_LT(wakeups, periods / 10);
  EXPECT_GT(wakeups, periods / 40);
}

TEST(LiveSession, KeepsWallClockPaceAndEveryPeriodReachesTheRing) {
  LiveSession s("t1", live_preset(), options());
  const auto ring = s.current()->ring;
  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t n0 = ring->next_seq();
  std::this_thread::sleep_for(1500ms);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::uint64_t n1 = ring->next_seq();
  // 1 kHz: one row per simulated millisecond, paced to the wall.
  EXPECT_NEAR(static_cast<double>(n1 - n0) / 1000.0 / wall, 1.0, 0.05);
  EXPECT_NEAR(s.real_time_factor(), 1.0, 0.05);
  std::vector<double> rows;
  Eigen::VectorXd x;
  const auto r = ring->read(n0, 100000, rows, x);
  ASSERT_GE(r.rows, 1000u);
  EXPECT_EQ(r.lost, 0u);
  const std::size_t nc = ring->cols(), it = column(s, "t");
  for (std::uint32_t i = 1; i < r.rows; ++i) {  // consecutive periods, none skipped
    ASSERT_NEAR(rows[i * nc + it] - rows[(i - 1) * nc + it], 1e-3, 1e-9) << i;
  }
  EXPECT_EQ(x.size(), 50);
  EXPECT_EQ(s.status()["state"], "running");
}

TEST(LiveSession, ANewReferenceMovesTheJointThere) {
  LiveSession s("t2", live_preset(), options(5.0));  // ×5: 2 s simulated in 0.4 s
  const double target = 95.0 * std::numbers::pi / 180.0;
  run(s, json{{"cmd", "set_reference"}, {"value", {target}}}.dump());
  const std::uint64_t from = s.current()->ring->next_seq();
  const std::vector<double> rows = rows_from(s, from, 2500);
  const std::size_t nc = s.current()->ring->cols();
  const std::size_t iq = column(s, "true.q"), ir = column(s, "ref.0");
  EXPECT_NEAR(rows[ir], target, 1e-12);  // the first period after the command has it
  const double q_end = rows[2499 * nc + iq];
  EXPECT_NEAR(q_end, target, 0.002 * 5 * std::numbers::pi / 180);  // within 2 % of the 5° step
  // and not there at the start: the step really happened
  EXPECT_GT(std::abs(rows[iq] - target), 0.08);
}

TEST(LiveSession, ATipForceShowsInTheTelemetryAndBendsTheArm) {
  LiveSession s("t3", live_preset(), options(2.0));
  const int tip = s.current()->run.mechanism->tip_node + 1;
  const std::uint64_t from = s.current()->ring->next_seq();
  run(s, R"({"cmd": "apply_force", "node": )" + std::to_string(tip) + R"(, "force": [0, -5, 0], "duration": 0.2})");
  const std::vector<double> rows = rows_from(s, from, 600);
  const std::size_t nc = s.current()->ring->cols();
  const std::size_t ify = column(s, "live.fy"), inode = column(s, "live.node");
  long active = 0;
  for (std::size_t i = 0; i < 600; ++i) {
    if (rows[i * nc + ify] != 0.0) {
      ++active;
      EXPECT_EQ(rows[i * nc + ify], -5.0);
      EXPECT_EQ(rows[i * nc + inode], tip);
    }
  }
  EXPECT_EQ(active, 200);  // 0.2 s at 1 kHz, exactly
  // A spring pull towards a point 5 cm off the tip: the tip moves towards it.
  Eigen::VectorXd x;
  std::vector<double> tmp;
  s.current()->ring->read(s.current()->ring->next_seq() - 1, 1, tmp, x);
  const NodePose p0 = node_pose(*s.current()->run.mechanism, x, tip - 1);
  // 5 cm along the tip's direction of travel about the motor axis (the arm's softest way).
  const MechanismJoint& j = s.current()->run.mechanism->joints[0];
  const Eigen::Vector3d tangent = j.axis0.cross(p0.position - j.point0).normalized();
  const Eigen::Vector3d goal = p0.position + 0.05 * tangent;
  run(s, json{{"cmd", "spring_pull"}, {"node", tip}, {"target", {goal.x(), goal.y(), goal.z()}},
              {"stiffness", 200}, {"damping", 2}}.dump());
  std::this_thread::sleep_for(600ms);
  s.current()->ring->read(s.current()->ring->next_seq() - 1, 1, tmp, x);
  const NodePose p1 = node_pose(*s.current()->run.mechanism, x, tip - 1);
  EXPECT_LT((p1.position - goal).norm(), (p0.position - goal).norm() - 0.002);
  run(s, R"({"cmd": "release"})");
}

TEST(LiveSession, PauseStepResumeAndSpeed) {
  LiveSession s("t4", live_preset(), options());
  std::this_thread::sleep_for(200ms);
  run(s, R"({"cmd": "pause"})");
  std::this_thread::sleep_for(100ms);  // the period in flight ends
  const auto ring = s.current()->ring;
  const std::uint64_t n0 = ring->next_seq();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(ring->next_seq(), n0);  // paused: nothing runs
  EXPECT_EQ(s.status()["state"], "paused");
  run(s, R"({"cmd": "step", "count": 37})");
  for (int i = 0; i < 100 && ring->next_seq() < n0 + 37; ++i) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(ring->next_seq(), n0 + 37);  // exactly 37 periods
  run(s, R"({"cmd": "speed", "value": 3})");
  run(s, R"({"cmd": "resume"})");
  std::this_thread::sleep_for(1200ms);
  EXPECT_NEAR(s.real_time_factor(), 3.0, 0.15);
  EXPECT_EQ(s.status()["speed"], 3.0);
}

TEST(LiveSession, ABadCommandIsRefusedAndTheRunGoesOn) {
  LiveSession s("t5", live_preset(), options());
  try {
    run(s, R"({"id": 4, "cmd": "set_controller", "patch": {"R": -1}})");
    ADD_FAILURE() << "a negative R was accepted";
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "patch.R");
  }
  try {
    run(s, R"({"cmd": "apply_force", "node": 999, "force": [0, 1, 0], "duration": 1})");
    ADD_FAILURE() << "node 999 was accepted";
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "node");
  }
  // A PID's measurement filters: above Nyquist, a deep notch, an unknown key, too many.
  const std::string pid = R"({"cmd": "set_controller", "spec": {"type": "pid", "kp": 39, "kd": 3.5, "tf": 0.001, "filters": )";
  for (auto [filters, field] : {std::pair{R"([{"type": "low_pass", "omega": 5000, "zeta": 0.5}])", "spec.filters[0].omega"},
                                std::pair{R"([{"type": "notch", "omega": 163, "zeta": 0.3, "depth": 2}])", "spec.filters[0].depth"},
                                std::pair{R"([{"type": "low_pass", "omega": 700, "zeta": 0.5, "depth": 0.1}])", "spec.filters[0].depth"},
                                std::pair{R"([{"type": "band_pass", "omega": 700, "zeta": 0.5}])", "spec.filters[0].type"},
                                std::pair{R"([{"type": "low_pass", "omega": 700, "zeta": 0.5, "x": 1}])", "spec.filters[0].x"},
                                std::pair{R"({"type": "low_pass"})", "spec.filters"}}) {
    try {
      run(s, pid + filters + "}}");
      ADD_FAILURE() << filters << " was accepted";
    } catch (const CommandError& e) {
      EXPECT_EQ(e.field, field) << e.detail;
    }
  }
  std::string nine = "[";
  for (int i = 0; i < 9; ++i) nine += std::string(i ? "," : "") + R"({"type": "low_pass", "omega": 700, "zeta": 0.5})";
  try {
    run(s, pid + nine + "]}}");
    ADD_FAILURE() << "nine filters were accepted";
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "spec.filters") << e.detail;
  }
  const std::uint64_t n0 = s.current()->ring->next_seq();
  std::this_thread::sleep_for(200ms);
  EXPECT_GT(s.current()->ring->next_seq(), n0 + 150);
  EXPECT_EQ(s.status()["state"], "running");
  EXPECT_EQ(s.status()["controller"]["R"], 1.0);  // the old controller still runs
  // A good patch is taken and reported.
  const json ack = run(s, R"({"cmd": "set_controller", "patch": {"R": 2}})");
  EXPECT_EQ(ack["controller"]["R"], 2.0);
  EXPECT_EQ(s.status()["controller"]["R"], 2.0);
}

TEST(LiveSession, ResetStartsANewRunWhoseSequenceNumbersGoOn) {
  LiveSession s("t6", live_preset(), options(4.0));
  run(s, R"({"cmd": "set_plant", "overrides": {"E_scale": 1.3}})");
  std::this_thread::sleep_for(300ms);
  const auto old_run = s.current();
  const json ack = run(s, R"({"cmd": "reset"})");
  EXPECT_EQ(ack["epoch"], 2);
  for (int i = 0; i < 100 && s.current() == old_run; ++i) std::this_thread::sleep_for(10ms);
  const auto now = s.current();
  ASSERT_NE(now, old_run);
  EXPECT_EQ(now->ring->first_seq(), old_run->ring->next_seq());  // numbers continue
  std::this_thread::sleep_for(200ms);
  std::vector<double> rows;
  Eigen::VectorXd x;
  const auto r = now->ring->read(now->ring->first_seq(), 1, rows, x);
  EXPECT_EQ(rows[column(s, "t")], 0.0);  // the new run starts at t = 0
  EXPECT_EQ(r.lost, 0u);
  EXPECT_EQ(s.status()["plant_overrides"]["E_scale"], 1.3);  // kept across the reset
  EXPECT_EQ(s.status()["epoch"], 2);
}

TEST(LiveSession, APresetReplacesTheRun) {
  LiveSession s("t7", live_preset(), options());
  const json ack = run(s, R"({"cmd": "preset", "name": "fig4_9_mpc_vs_pid", "run": "pid_nonlinear"})");
  EXPECT_EQ(ack["epoch"], 2);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(s.status()["preset"], "fig4_9_mpc_vs_pid");
  EXPECT_EQ(s.status()["controller"]["type"], "pid");
  try {
    run(s, R"({"cmd": "preset", "name": "no_such_experiment"})");
    ADD_FAILURE();
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "name");
  }
}

TEST(SessionManager, CapsSessionsAndReapsIdleOnes) {
  SessionManagerOptions o;
  o.config_dir = FLEXLAB_CONFIG_DIR;
  o.max_sessions = 2;
  o.idle_timeout = std::chrono::seconds(0);
  SessionManager m(o);
  EXPECT_THROW(m.create({{"speed", 100}}), std::invalid_argument);
  EXPECT_THROW(m.create({{"presett", "x"}}), std::invalid_argument);
  EXPECT_THROW(m.create({{"preset", "../etc/passwd"}}), std::invalid_argument);
  auto a = m.create(json::object());
  a->attach(true);  // a client keeps it alive
  auto b = m.create({{"speed", 2}});
  EXPECT_THROW(m.create(json::object()), std::length_error);
  std::this_thread::sleep_for(10ms);
  EXPECT_EQ(m.reap(), 1);  // b: no client, idle
  EXPECT_EQ(m.size(), 1u);
  EXPECT_NE(m.find(a->id()), nullptr);
  a->detach(true);
}

TEST(LiveSession, AFaultedRunReportsItsErrorAndTheOthersGoOn) {
  // A P controller of absurd gain and torque limit: the first step of the
  // reference asks for ~1e11 N·m and the plant's integration diverges.
  SessionSource bad = live_preset();
  bad.experiment["torque_limit"] = 0;
  bad.experiment["controller"] = {{"type", "pid"}, {"measurement", "q"}, {"kp", 1e12}, {"torque_limit", 1e12}};
  bad.experiment["scenario"]["reference"]["changes"] = json::array({{{"t", 0.01}, {"value", {1.7}}}});
  LiveSession healthy("t8a", live_preset(), options());
  LiveSession faulty("t8b", bad, options());
  for (int i = 0; i < 300 && faulty.status()["state"] != "faulted"; ++i) std::this_thread::sleep_for(10ms);
  const json st = faulty.status();
  ASSERT_EQ(st["state"], "faulted") << st.dump();
  EXPECT_NE(st["error"].get<std::string>().find("rig.advance_to"), std::string::npos) << st["error"];
  EXPECT_EQ(faulty.flags(), kFrameFaulted);
  // The other session never noticed.
  const std::uint64_t n0 = healthy.current()->ring->next_seq();
  std::this_thread::sleep_for(300ms);
  EXPECT_GT(healthy.current()->ring->next_seq(), n0 + 250);
  EXPECT_EQ(healthy.status()["state"], "running");
  // A preset starts the faulted session again.
  run(faulty, R"({"cmd": "preset", "name": "live_lshape"})");
  for (int i = 0; i < 100 && faulty.status()["state"] != "running"; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(faulty.status()["state"], "running");
  EXPECT_EQ(faulty.status()["error"], "");
}

TEST(LiveSession, MuSynthesisIsDesignedBesideTheCommandsWithProgress) {
  // D-K iteration takes seconds: it runs before the command lock, so another command
  // sent meanwhile is answered at once, the run goes on, and the design's progress
  // (one event per D-K iteration) reaches the caller before the ack.
  LiveSession s("t_mu", live_preset(), options(2.0));
  const json spec = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig5_19_mu_step.json")["controller"];
  std::vector<json> events;
  std::mutex events_mu;
  json ack;
  std::atomic<bool> done{false};
  std::thread designer([&] {
    const std::string text = json{{"cmd", "set_controller"}, {"spec", spec}}.dump();
    const SessionCommand c = parse_session_command(std::string_view(text), s.limits());
    ack = s.execute(c, [&](const json& e) {
      std::lock_guard<std::mutex> lock(events_mu);
      events.push_back(e);
    });
    done = true;
  });
  std::this_thread::sleep_for(300ms);
  const std::uint64_t n0 = s.current()->ring->next_seq();
  const auto t0 = std::chrono::steady_clock::now();
  run(s, R"({"cmd": "set_reference", "value": [1.58]})");
  const double answered = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool still_designing = !done;
  designer.join();
  EXPECT_TRUE(still_designing);  // the reference was set while D-K ran
  EXPECT_LT(answered, 0.5);
  EXPECT_GT(s.current()->ring->next_seq(), n0 + 500);  // ≥ 0.5 s of the run at 2× meanwhile
  EXPECT_EQ(ack["controller"]["type"], "mu_synthesis");
  EXPECT_EQ(s.status()["controller"]["type"], "mu_synthesis");
  ASSERT_GE(events.size(), 2u);
  for (std::size_t k = 0; k < events.size(); ++k) {
    EXPECT_EQ(events[k]["step"], "dk_iteration");
    EXPECT_EQ(events[k]["iteration"], static_cast<int>(k) + 1);
    EXPECT_GT(events[k]["peak_mu"].get<double>(), 0);
  }
}

TEST(LiveSession, RobustControllersAreSelectableAndAFailedSynthesisChangesNothing) {
  // The loop-shaping design of fig5_14_robust_step (Hankel reduction + SB10ID + Tustin)
  // is synthesized by the command, off the control path; the run goes on under it. A
  // synthesis that cannot succeed (no γ ≤ gamma_max) is refused naming the field, and
  // the running controller stays.
  LiveSession s("t_robust", live_preset(), options(2.0));
  const json cfg = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/fig5_14_robust_step.json");
  json ls;
  for (const auto& v : cfg["variants"])
    if (v["controller"]["type"] == "hinf_loop_shaping") ls = v["controller"];
  const json ack = run(s, json{{"cmd", "set_controller"}, {"spec", ls}}.dump());
  EXPECT_EQ(ack["controller"]["type"], "hinf_loop_shaping");
  const std::uint64_t n0 = s.current()->ring->next_seq();
  const std::vector<double> rows = rows_from(s, n0, 1500);
  const std::size_t width = s.current()->layout["columns"].size(), iq = column(s, "true.q");
  double worst = 0;
  for (std::size_t k = 0; k < 1500; ++k) worst = std::max(worst, std::abs(rows[k * width + iq] - std::numbers::pi / 2));
  EXPECT_LT(worst, 0.01);  // held upright (the switch is bumpless)
  json bad = cfg["controller"];  // hinf_mixed: γ_opt ≈ 2.5
  bad["gamma_start"] = 0.5;
  bad["gamma_max"] = 1.0;
  try {
    run(s, json{{"cmd", "set_controller"}, {"spec", bad}}.dump());
    ADD_FAILURE() << "an impossible synthesis was accepted";
  } catch (const CommandError& e) {
    EXPECT_EQ(e.field, "spec");
    EXPECT_NE(e.detail.find("design failed"), std::string::npos) << e.detail;
  }
  EXPECT_EQ(s.status()["controller"]["type"], "hinf_loop_shaping");
  EXPECT_EQ(s.status()["state"], "running");
}

}  // namespace test_live_session
