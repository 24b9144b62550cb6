// Controller design from JSON (hardware/experiment/controller_design.h) on the L-shape's linear
// model: offset-free MPC under a constant torque disturbance (and the visible offset
// without the disturbance estimate), LQG from two sensors, and errors naming fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

#include "hardware/experiment/controller_design.h"
#include "hardware/loop.h"
#include "hardware/sim_rig.h"
#include "model/linear_plant.h"

using namespace flexlab;
using nlohmann::json;

namespace test_controller_design {

struct Bench {
  Mechanism mech = load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
  LinearModel lm;
  explicit Bench(double q_deg) { lm = linearize(mech, Eigen::VectorXd::Constant(1, q_deg * std::numbers::pi / 180)); }

  // Runs `spec` on the linear plant measuring `sensors` (empty: full state) for `T` s at
  // Ts with a step of the reference by dq at 0.05 s and a torque disturbance d from 0.5 s.
  // Returns q − reference at the end.
  double final_error(const json& spec, const std::vector<std::string>& sensors, double Ts, double T,
                     double dq, double d) {
    DesignContext ctx;
    ctx.mechanism = &mech;
    ctx.model = &lm;
    ctx.Ts = Ts;
    SimRigConfig rc;
    for (const auto& l : sensors) {
      SensorSpec s;
      s.state_index = mech.state_index(l);
      rc.sensors.push_back(s);
      ctx.measured_states.push_back(s.state_index);
    }
    if (sensors.empty()) {
      for (int i = 0; i < static_cast<int>(lm.F.rows()); ++i) ctx.measured_states.push_back(i);
    }
    auto rig = std::make_shared<SimRig>(std::make_shared<LinearPlant>(lm, mech.tip_node + 1), rc);
    rig->reset(0.0, lm.equilibrium.x);
    LoopSetup s;
    s.rig = rig;
    s.controller = design_controller(spec, ctx);
    s.scenario.Ts = Ts;
    s.scenario.duration = T;
    const double q0 = lm.equilibrium.q[0];
    s.scenario.reference_initial = Eigen::VectorXd::Constant(1, q0);
    s.scenario.reference.push_back({0.05, Eigen::VectorXd::Constant(1, q0 + dq), 0.0});
    if (d != 0) s.scenario.torque_pulses.push_back({0.5, T, Eigen::VectorXd::Constant(1, d)});
    Loop loop(s);
    const LoopResult r = loop.run_batch();
    EXPECT_TRUE(r.ok) << r.error;
    const Eigen::VectorXd q = loop.recorder().column("true.q");
    return q[q.size() - 1] - (q0 + dq);
  }
};

json mpc_spec() {
  return {{"type", "mpc"}, {"Hp", 20}, {"Hc", 5}, {"outputs", {"q", "u12"}}, {"Q", {1e3, 1e7}},
          {"R1", 10.0}, {"torque_bounds", {{"min", -8}, {"max", 8}, {"about", "equilibrium"}}},
          {"estimator", {{"process_noise", 1e2}, {"disturbance_noise", 1e5},
                         {"output_disturbance_noise", 1e-5}, {"measurement_noise", {1e-10, 1e-12}}}}};
}

TEST(ControllerDesign, MpcIsOffsetFreeUnderAConstantTorqueDisturbance) {
  Bench b(0.0);
  const double with = b.final_error(mpc_spec(), {"q", "u12"}, 0.01, 6.0, 0.2, -1.5);
  json full = mpc_spec();
  full["estimator"] = "none";
  const double without = b.final_error(full, {}, 0.01, 3.0, 0.2, -1.5);
  std::printf("MPC final error under a -1.5 N·m disturbance: %.2e rad with d-estimate, %.2e rad without\n",
              with, without);
  // The offset decays (slowly: R1 = 10 makes the last 0.01° creep in over seconds)
  // while the full-state MPC without a disturbance model keeps 100× more.
  EXPECT_LT(std::abs(with), 3e-4);
  EXPECT_GT(std::abs(without), 100 * std::abs(with));
}

TEST(ControllerDesign, LqgFromTwoSensorsTracksTheStep) {
  Bench b(90.0);
  const json lqg = {{"type", "lqr"}, {"discrete", true},
                    {"weights", {{"u", 1e7}, {"du", 1.0}, {"q", 2e5}, {"dq", 10.0}}}, {"R", 1.0},
                    {"estimator", {{"process_noise", 100.0}, {"measurement_noise", {1e-10, 1e-14}}}}};
  const double e = b.final_error(lqg, {"q", "u19"}, 1e-3, 1.0, 0.07, 0.0);
  EXPECT_LT(std::abs(e), 1e-4);
}

TEST(ControllerDesign, ErrorsNameTheField) {
  Bench b(90.0);
  DesignContext ctx;
  ctx.mechanism = &b.mech;
  ctx.model = &b.lm;
  ctx.Ts = 1e-3;
  for (int i = 0; i < static_cast<int>(b.lm.F.rows()); ++i) ctx.measured_states.push_back(i);
  auto err = [&](const json& spec) {
    try {
      design_controller(spec, ctx);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const json w = {{"q", 1.0}};
  EXPECT_NE(err({{"type", "lqr"}, {"weights", w}, {"R", 0.0}}).find("controller.R"), std::string::npos);
  EXPECT_NE(err({{"type", "lqr"}}).find("controller"), std::string::npos);
  EXPECT_NE(err({{"type", "lqr"}, {"weights", {{"q", NAN}}}}).find("controller.weights.q"), std::string::npos);
  // A continuous design too fast for the 1 kHz loop: refused, not run.
  EXPECT_NE(err({{"type", "lqr"}, {"weights", {{"u", 1e7}, {"q", 4e4}}}, {"R", 1.0}}).find("does not stabilize"),
            std::string::npos);
  EXPECT_NE(err({{"type", "mpc"}, {"Hp", 5}, {"Hc", 6}}).find("controller.Hc"), std::string::npos);
  EXPECT_NE(err({{"type", "mpc"}, {"Hp", kMaxHp + 1}}).find("controller.Hp"), std::string::npos);
  EXPECT_NE(err({{"type", "mpc"}, {"Q", {1.0, -1.0}}}).find("controller.Q[1]"), std::string::npos);
  EXPECT_NE(err({{"type", "mpc"}, {"outputs", {"u19"}}}).find("controller.outputs"), std::string::npos);
  EXPECT_NE(err({{"type", "pid"}, {"kp", -1.0}}).find("controller.kp"), std::string::npos);
  EXPECT_NE(err({{"type", "pid"}, {"measurement", "u99"}}).find("controller.measurement"), std::string::npos);
  EXPECT_NE(err({{"type", "open_loop"}, {"torque", {1.0, 2.0}}}).find("controller.torque"), std::string::npos);
  EXPECT_NE(err({{"type", "lqr"}, {"weights", w}, {"discrete", "yes"}}).find("controller.discrete"), std::string::npos);
  {  // 10 s of horizon at 100 Hz: far too long for the unstable arm at 90° (e^{4.7/s · 10 s})
    DesignContext slow = ctx;
    slow.Ts = 0.01;
    try {
      design_controller({{"type", "mpc"}, {"Hp", 1000}, {"Hc", 5}, {"outputs", {"q"}}, {"estimator", "none"}}, slow);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("controller.Hp"), std::string::npos) << e.what();
    }
  }
  EXPECT_NE(err({{"type", "mpc"}, {"outputs", {"q"}}, {"estimator", "none"},
                 {"output_bounds", {{{"state", "q"}, {"min", 1.0}, {"max", 0.0}}}}})
                .find("controller.output_bounds"), std::string::npos);
  // Full state means every state, in order: a shuffled rig is refused.
  DesignContext shuffled = ctx;
  std::reverse(shuffled.measured_states.begin(), shuffled.measured_states.end());
  try {
    design_controller({{"type", "lqr"}, {"weights", w}, {"discrete", true}}, shuffled);
    ADD_FAILURE() << "a reversed sensor order was taken for the full state";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("in state order"), std::string::npos) << e.what();
  }
}

}  // namespace test_controller_design
