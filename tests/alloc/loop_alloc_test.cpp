// The control period allocates nothing: once a run is going, Loop::step() — the rig's
// read and write, the reference and disturbances, the controller, the estimator, the
// record — makes no heap allocation, for every controller a hardware run uses.
//
// Counted: malloc/calloc/realloc on the Loop's thread only (tests/malloc_counter.h's
// t_count_mallocs), over kPeriods periods after kWarmup periods of warm-up.
//   SimRig runs: each experiment's own Loop (prepare_experiment: its controller,
//     estimator, sensors, scenario), its plant wrapped so that what the plant does
//     inside set_input() and advance_to() is counted apart (the plant is not the
//     control path: CVODE allocates as it pleases); everything else is counted.
//   NetworkRig runs: the hardware path (run_experiment_on_rig's make_rig) against the
//     rig emulator over loopback, paced by a RealTimeClock: the emulator's thread
//     allocates and is not counted. Real time: this executable runs alone (RUN_SERIAL).
// The harness can fail: a controller that allocates is counted, and another thread's
// allocation is not.
// This file is test_alloc's only translation unit that includes malloc_counter.h
// (it defines malloc): put further allocation tests here.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "control/open_loop.h"
#include "control/pid.h"
#include "hardware/experiment/controller_design.h"
#include "hardware/experiment/experiment.h"
#include "hardware/experiment/hardware_run.h"
#include "hardware/network_rig.h"
#include "hardware/realtime_clock.h"
#include "hardware/emulator/rig_emulator.h"
#include "hardware/sim_rig.h"
#include "model/json_fields.h"
#include "tests/hardware/test_plants.h"
#include "tests/malloc_counter.h"

namespace flexlab {
namespace loop_alloc_test {

using nlohmann::json;

constexpr int kWarmup = 10;
constexpr int kPeriods = 1000;

// ---- counting -------------------------------------------------------------------

// While alive, this thread's allocations go to `into` instead of t_mallocs.
class CountApart {
 public:
  explicit CountApart(long& into) : into_(into), before_(t_mallocs) {}
  ~CountApart() {
    into_ += t_mallocs - before_;
    t_mallocs = before_;
  }
  CountApart(const CountApart&) = delete;
  CountApart& operator=(const CountApart&) = delete;

 private:
  long& into_;
  long before_;
};

// A plant whose own allocations are counted apart from the Loop's.
class PlantApart : public Plant {
 public:
  explicit PlantApart(std::shared_ptr<Plant> p) : p_(std::move(p)) {}
  int num_states() const override { return p_->num_states(); }
  int num_actuators() const override { return p_->num_actuators(); }
  std::vector<std::string> state_labels() const override { return p_->state_labels(); }
  void reset(double t0, const Eigen::VectorXd& x0) override { p_->reset(t0, x0); }
  void set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) override {
    CountApart apart(mallocs);
    p_->set_input(torque, loads);
  }
  void advance_to(double t) override {
    CountApart apart(mallocs);
    p_->advance_to(t);
  }
  double time() const override { return p_->time(); }
  const Eigen::VectorXd& state() const override { return p_->state(); }

  long mallocs = 0;  // inside set_input and advance_to while counting

 private:
  std::shared_ptr<Plant> p_;
};

struct Counted {
  long mallocs = -1;       // the Loop's thread, the plant's own excluded
  long plant_mallocs = 0;  // the plant's own
  int periods = 0;         // periods completed while counting
  std::string error;       // the Loop's, if it stopped
};

// kWarmup periods, then kPeriods counted ones.
Counted count_periods(Loop& loop, PlantApart* plant = nullptr) {
  Counted c;
  for (int k = 0; k < kWarmup; ++k) {
    if (!loop.step()) {
      c.error = "warm-up: " + loop.result().error;
      return c;
    }
  }
  if (plant) plant->mallocs = 0;
  t_mallocs = 0;
  t_count_mallocs = true;
  int done = 0;
  while (done < kPeriods && loop.step()) ++done;
  t_count_mallocs = false;
  c.mallocs = t_mallocs;
  c.plant_mallocs = plant ? plant->mallocs : 0;
  c.periods = done;
  if (!loop.result().ok) c.error = loop.result().error;
  return c;
}

void expect_none(const Counted& c, const std::string& what) {
  EXPECT_EQ(c.error, "") << what;
  EXPECT_EQ(c.periods, kPeriods) << what;
  EXPECT_EQ(c.mallocs, 0) << what << ": heap allocations in " << c.periods << " periods";
  std::printf("%-34s %4d periods: %ld allocations on the control path (the plant's own: %ld)\n",
              what.c_str(), c.periods, c.mallocs, c.plant_mallocs);
}

// ---- experiments ----------------------------------------------------------------

json experiment(const std::string& name) {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/" + name + ".json");
  // Long enough for the warm-up and the counted periods at the scenario's Ts (a
  // variant's shorter Ts only makes more).
  const double Ts = c["scenario"]["Ts"].get<double>();
  const double need = (kWarmup + kPeriods + 5) * Ts;
  c["scenario"]["duration"] = std::max(c["scenario"]["duration"].get<double>(), need);
  return c;
}

struct SimRun {
  std::shared_ptr<PreparedExperiment> prepared;
  PreparedRun run;
  std::shared_ptr<PlantApart> plant;
};

// The experiment's run `label` ("" = its first) on its SimRig, the plant counted apart.
SimRun on_sim_rig(const json& c, const std::string& label, RunOptions o = {}) {
  o.only_run = label;
  o.first_run_only = label.empty();
  SimRun r;
  r.prepared = prepare_experiment(c, FLEXLAB_CONFIG_DIR, o);
  r.run = prepared_run(*r.prepared, 0);
  r.plant = std::make_shared<PlantApart>(make_run_plant(*r.prepared, 0, r.run.plant_overrides));
  r.run.rig->replace_plant(r.plant);
  return r;
}

struct Case {
  const char* what;        // the controller
  const char* experiment;  // config/experiments/<experiment>.json
  const char* run;         // its run label ("" = the first)
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.what; }

class LoopOnSimRig : public ::testing::TestWithParam<Case> {};

TEST_P(LoopOnSimRig, APeriodAllocatesNothing) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  const Case& k = GetParam();
  json config = experiment(k.experiment);
  // The PID's own experiment on the nonlinear plant costs CVODE 17 s here (its loop
  // does not settle, docs/experiments.md): its linear plant serves as well.
  if (std::string(k.run) == "pid_linear") config["plants"] = {"linear"};
  SimRun r = on_sim_rig(config, k.run);
  const Counted c = count_periods(*r.run.loop, r.plant.get());
  expect_none(c, std::string(k.what) + " (" + k.experiment + (*k.run ? std::string(" ") + k.run : "") + ")");
#endif
}

INSTANTIATE_TEST_SUITE_P(
    Controllers, LoopOnSimRig,
    ::testing::Values(Case{"lqr", "live_lshape", ""},                  // full state
                      Case{"lqr, input delay", "rig_lshape_lqr", ""},  // + actuator delay, prediction
                      Case{"lqg", "live_lshape_lqg", ""},              // Kalman filter, encoder, strain
                      Case{"lqg, input delay", "rig_lshape_lqg", ""},
                      Case{"pid", "fig4_9_mpc_vs_pid", "pid_linear"},
                      Case{"pid with measurement filters", "fig4_9_mpc_vs_pid", "pid_shaped_nonlinear"},
                      Case{"mpc 100 Hz", "fig4_9_mpc_vs_pid", "mpc_nonlinear"},
                      Case{"mpc 1 kHz (Hp 200, Hc 50)", "fig4_3_mpc_rate", "1kHz_nonlinear"},
                      Case{"hybrid (lqr, load pulse)", "fig6_5_hybrid", ""},
                      Case{"hybrid (lqg, noisy sensors)", "fig6_hybrid_noise", ""},
                      Case{"hybrid (live compliant)", "live_lshape_compliant", ""},
                      Case{"H-inf mixed sensitivity (sensor pulse)", "fig5_16_robust_disturbance", "mixed_nominal_nonlinear"},
                      Case{"H-inf loop shaping", "fig5_14_robust_step", "ls_nominal_nonlinear"},
                      Case{"open loop, torque pulse", "fig2_4_impulse", ""},
                      Case{"open loop, loop observer", "fig2_6_observer", ""},
                      Case{"open loop, modal discrete Kalman filter", "fig2_6_observer", "discrete_nonlinear"}),
    [](const ::testing::TestParamInfo<Case>& i) {
      std::string n = std::string(i.param.experiment) + "_" + i.param.run;
      for (char& ch : n) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return n;
    });

// A SimRig with every sensor and actuator model — noise, quantisation, a sensor delay,
// a rate sensor, saturation, an actuator delay — under a PID, with torque and load
// pulses: nothing on the rig's side allocates either.
TEST(LoopOnSimRig, EverySensorAndActuatorModelAllocatesNothing) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  auto plant = std::make_shared<PlantApart>(test::spring_mass_damper(1.0, 0.5, 4.0));
  SimRigConfig rc;
  rc.sensors = {{1, {1e-4, 1e-3, 3}, "x"}, {0, {0.0, 0.0, 1}, "v"}, {0, {1e-3, 0.0, 0}, "", true}};
  rc.torque_limit = Eigen::VectorXd::Constant(1, 2.0);
  rc.actuator_delay_samples = 2;
  rc.seed = 7;
  auto rig = std::make_shared<SimRig>(plant, rc);
  rig->reset(0.0, Eigen::Vector2d(0.0, 0.05));
  PidParams pp;
  pp.kp = 20;
  pp.ki = 5;
  pp.kd = 2;
  pp.u_min = -3;
  pp.u_max = 3;
  Scenario sc{.duration = 1.2, .Ts = 1e-3};
  sc.reference_initial = Eigen::VectorXd::Constant(1, 0.1);
  sc.reference.push_back({0.3, Eigen::VectorXd::Constant(1, 0.0), 0.2});
  sc.torque_pulses.push_back({0.2, 0.05, Eigen::VectorXd::Constant(1, 1.0)});
  NodalLoad f;
  f.node = 1;
  f.force = Eigen::Vector3d(0.5, 0.0, 0.0);
  sc.load_pulses.push_back({0.5, 0.3, f});
  Loop loop({.rig = rig, .controller = std::make_shared<PidController>(pp), .scenario = sc});
  expect_none(count_periods(loop, plant.get()), "pid, every sensor model (test plant)");
  EXPECT_EQ(rig->measurement_labels(), (std::vector<std::string>{"x", "v", "dv"}));
#endif
}

// A sink like the live server's ring: copies the row into storage it already has.
struct CopySink : SampleSink {
  std::vector<double> row = std::vector<double>(4096);
  Eigen::VectorXd state = Eigen::VectorXd::Zero(64);
  long rows = 0;
  void on_sample(const double* r, std::size_t n, const Eigen::VectorXd& x) override {
    std::copy(r, r + std::min(n, row.size()), row.begin());
    for (Eigen::Index i = 0; i < std::min(x.size(), state.size()); ++i) state[i] = x[i];
    ++rows;
  }
};

// A live session's Loop (unbounded, no rows kept, a sink, live inputs) with what a
// person does in the warm-up: a new reference on a ramp, a force pulse, a spring pull,
// and a retuned controller switched in; the periods after allocate nothing.
TEST(LoopLive, APeriodAllocatesNothingWithLiveInputsAndAfterASwitch) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  RunOptions o;
  o.unbounded = true;
  o.keep_samples = false;
  o.live_inputs = true;
  auto sink = std::make_shared<CopySink>();
  o.sink = sink;
  const json c = experiment("live_lshape");
  SimRun r = on_sim_rig(c, "", o);
  Loop& loop = *r.run.loop;
  ASSERT_TRUE(loop.live());
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(loop.step());
  LiveInputs& live = *loop.live();
  live.set_reference(Eigen::VectorXd::Constant(1, 1.6), 0.5);
  NodalLoad push;
  push.node = 5;
  push.force = Eigen::Vector3d(1.0, 0.0, 0.0);
  live.apply_force(push, 0.3);
  live.spring_pull(5, Eigen::Vector3d(0.3, 0.0, 0.6), 50.0, 1.0);
  json spec = c["controller"];
  spec["weights"]["q"] = 1e5;
  loop.replace_controller(design_controller(spec, r.run.design));
  const Counted n = count_periods(loop, r.plant.get());
  EXPECT_EQ(loop.controller_switches(), 1) << loop.last_switch_error();
  EXPECT_GE(sink->rows, kWarmup + kPeriods);
  expect_none(n, "lqr, live inputs, switched");
#endif
}

// ---- the hardware path ----------------------------------------------------------

// run_experiment_on_rig's Loop — NetworkRig, RealTimeClock — against the emulator,
// armed, stepped here so that only this thread is counted.
Counted on_network_rig(const std::string& name) {
  json c = experiment(name);
  RigKey key;  // the rig protocol's (authenticated: the MAC of every packet is on the control path)
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i + 1);
  RigEmulator emu(RigEmulatorConfig{c, FLEXLAB_CONFIG_DIR, "127.0.0.1", 0, 1, {}, {}, key, false});
  emu.start();
  std::shared_ptr<NetworkRig> rig;
  RunOptions o;
  o.first_run_only = true;
  o.clock = std::make_shared<RealTimeClock>();
  o.make_rig = [&](const SimRig& twin, double Ts) {
    // Both watchdogs at 200 periods: a loaded test machine is not a fault here.
    rig = std::make_shared<NetworkRig>(
        network_rig_config("udp://127.0.0.1:" + std::to_string(emu.port()), twin, Ts, 200, 200, key));
    return rig;
  };
  auto prepared = prepare_experiment(c, FLEXLAB_CONFIG_DIR, o);
  Loop& loop = *prepared_run(*prepared, 0).loop;
  rig->arm();
  const Counted n = count_periods(loop);
  rig->disarm();
  const NetworkRigStats s = rig->stats();
  std::printf("  rig: %ld sensor packets accepted, %ld lost, %ld repeats, %ld commands sent\n",
              s.sensor_accepted, s.lost, s.repeats, s.commands_sent);
  EXPECT_GT(s.sensor_accepted, kPeriods / 10);  // the emulator keeps up on a loaded machine, roughly
  EXPECT_FALSE(s.faulted) << s.fault;
  emu.stop();
  return n;
}

TEST(LoopOnNetworkRig, APeriodAllocatesNothingWithLqr) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  expect_none(on_network_rig("rig_lshape_lqr"), "lqr over the network rig");
#endif
}

TEST(LoopOnNetworkRig, APeriodAllocatesNothingWithLqg) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  expect_none(on_network_rig("rig_lshape_lqg"), "lqg over the network rig");
#endif
}

// ---- the harness can fail -------------------------------------------------------

// Holds a torque, but builds a temporary each period as update() once did.
class AllocatingController : public OpenLoopController {
 public:
  explicit AllocatingController(Eigen::VectorXd torque) : OpenLoopController(std::move(torque)) {}
  const Eigen::VectorXd& update(double, const Eigen::VectorXd& y, const Eigen::VectorXd&) override {
    const Eigen::VectorXd scratch = 2.0 * y;  // a heap temporary
    sink_ += scratch.sum();
    return torque();
  }
  double sink_ = 0;
};

TEST(AllocationHarness, CountsAnAllocatingControllerAndOnlyThisThread) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  SimRun r = on_sim_rig(experiment("fig2_4_impulse"), "");
  Loop& held = *r.run.loop;
  // The same rig and scenario with a controller that allocates once per period.
  LoopSetup s;
  s.rig = r.run.rig;
  s.controller = std::make_shared<AllocatingController>(held.controller().update(0, Eigen::VectorXd(), Eigen::VectorXd()));
  s.scenario = held.scenario();
  Loop loop(s);
  const Counted c = count_periods(loop, r.plant.get());
  EXPECT_EQ(c.error, "");
  EXPECT_EQ(c.periods, kPeriods);
  EXPECT_GE(c.mallocs, kPeriods) << "the counter missed the controller's temporaries";
  EXPECT_GT(c.plant_mallocs, 0) << "the nonlinear plant allocates: counted apart";

  // Another thread's allocations are not this thread's, and are its own.
  std::atomic<int> stage{0};
  std::atomic<long> theirs{-1};
  std::thread other([&] {
    while (stage.load() != 1) {
    }
    t_count_mallocs = true;
    std::vector<double> v(1000, 1.0);
    volatile double keep = v[999];
    (void)keep;
    t_count_mallocs = false;
    theirs = t_mallocs;
    stage = 2;
  });
  t_mallocs = 0;
  t_count_mallocs = true;
  stage = 1;
  while (stage.load() != 2) {
  }
  t_count_mallocs = false;
  other.join();
  EXPECT_EQ(t_mallocs, 0) << "the other thread's vector was counted here";
  EXPECT_GE(theirs.load(), 1) << "the other thread's vector was not counted there";
#endif
}

}  // namespace loop_alloc_test
}  // namespace flexlab
