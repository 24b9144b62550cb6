// The hardware path end to end over loopback: FlexLab's Loop with a NetworkRig and a
// RealTimeClock against flexlab-rig's emulator (the nonlinear plant), in real time.
// The reference is the same experiment on the SimRig in batch (an independent run of
// the same plant without the network). Faults: packet loss, a frozen rig, a dead host,
// an e-stop. These tests pace to the wall clock: they run alone (RUN_SERIAL).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <numbers>
#include <memory>
#include <thread>

#include "hardware/experiment/experiment.h"
#include "hardware/experiment/hardware_run.h"
#include "hardware/network_rig.h"
#include "hardware/emulator/rig_emulator.h"
#include "model/json_fields.h"

namespace flexlab {
namespace hardware_loop_test {

using nlohmann::json;
constexpr double kDeg = 180.0 / std::numbers::pi;

// The rig protocol's pre-shared key of these runs (both sides).
RigKey lab_key() {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0xE1 ^ (13 * i));
  return k;
}

json experiment(double duration) {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/rig_lshape_lqr.json");
  c["scenario"]["duration"] = duration;
  return c;
}

struct Emulator {
  RigEmulator rig;
  explicit Emulator(const json& c, RigFaults f = {})
      : rig(RigEmulatorConfig{c, FLEXLAB_CONFIG_DIR, "127.0.0.1", 0, 1, f, {}, lab_key(), false}) {
    rig.start();
  }
  std::string url() const { return "udp://127.0.0.1:" + std::to_string(rig.port()); }
};

HardwareRunOptions options(const Emulator& e) {
  HardwareRunOptions o;
  o.url = e.url();
  o.arm = true;
  o.key = lab_key();
  return o;
}

// The tracking tests run with both watchdogs at 100 periods (the default is 20): the
// emulator's plant costs about 2 µs a period and keeps 1 kHz, but this 2-core VM itself
// stalls a sleeping thread by up to 18 ms (two threads waking every 1 ms for 10 s, idle
// machine), and such a stall is not what these tests judge. The watchdogs' own timing
// is tested below with 20 and 10 periods.
HardwareRunOptions tracking_options(const Emulator& e) {
  HardwareRunOptions o = options(e);
  o.stale_periods = 100;
  o.rig_watchdog_periods = 100;
  return o;
}

// A run the machine starved is not the network loop's behaviour: the watchdog tripped
// (no packet for 100 periods: a stalled VM; with 20 periods this 2-core machine tripped
// it under 5 % loss, where 20 losses in a row have odds of 1e-26), the host found no new sensor
// frame in more than 1 % of the periods beyond the packets the faults dropped, or it
// overran more than 10 wake-ups (CI saw 607 repeats and a 3.8 ms stall once, and the
// step then overshot 32 %; another time a 21 ms stall under 5 % loss). Such a run is
// tried again on a fresh rig if it also misses the test's bounds (`tracks`), at most
// three times; the last one is judged as it is. A starved run within the bounds passes.
ExperimentResult run_unless_starved(const json& c, const RigFaults& f, std::unique_ptr<Emulator>& emu,
                                    const std::function<bool(const ExperimentResult&)>& tracks) {
  ExperimentResult hw;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    emu = std::make_unique<Emulator>(c, f);
    hw = run_experiment_on_rig(c, FLEXLAB_CONFIG_DIR, tracking_options(*emu));
    std::string starved;
    if (!hw.ok()) {
      if (hw.runs[0].result.error.find("watchdog") == std::string::npos) break;  // a real failure: judged by the test
      starved = hw.runs[0].result.error;
    } else {
      const json& r = hw.summary["hardware"]["rig"];
      const long periods = hw.summary["hardware"]["timing"]["periods"].get<long>();
      const long unexplained = r["repeats"].get<long>() - r["lost"].get<long>();
      const long overruns = hw.summary["hardware"]["timing"]["overruns"].get<long>();
      if ((unexplained <= periods / 100 && overruns <= 10) || tracks(hw)) break;
      starved = std::to_string(unexplained) + " repeats beyond the lost packets, " + std::to_string(overruns) +
                " overruns";
    }
    std::printf("attempt %d starved (%s)%s\n", attempt, starved.c_str(), attempt < 3 ? ": once more" : "");
  }
  return hw;
}

// q [rad] of a run, sample by sample: the true angle on the SimRig, the encoder's on the rig.
Eigen::VectorXd q_of(const ExperimentRun& r) {
  const Recorder& rec = r.loop->recorder();
  return rec.has_column("true.q") ? rec.column("true.q") : rec.column("y.q");
}

TEST(HardwareLoop, LqrThroughTheEmulatorTracksLikeTheSimRig) {
  const json c = experiment(10.0);
  const ExperimentResult sim = run_experiment(c, FLEXLAB_CONFIG_DIR);
  ASSERT_TRUE(sim.ok());
  const Eigen::VectorXd qs = q_of(sim.runs[0]);
  const json& ss = sim.summary["step"]["nonlinear"];
  // The network adds about one period of delay: the step response stays the SimRig's
  // within a fraction of the 5° step, and both end on the reference.
  const auto tracks = [&](const ExperimentResult& hw) {
    const json& sh = hw.summary["step"]["nonlinear"];
    return (qs - q_of(hw.runs[0])).cwiseAbs().maxCoeff() * kDeg < 0.5 &&
           std::abs(sh["rise_time_s"].get<double>() - ss["rise_time_s"].get<double>()) <= 0.02 &&
           std::abs(sh["overshoot_percent"].get<double>() - ss["overshoot_percent"].get<double>()) <= 5.0 &&
           std::abs(sh["final_error_deg"].get<double>()) < 0.05;
  };
  std::unique_ptr<Emulator> emu;
  const ExperimentResult hw = run_unless_starved(c, {}, emu, tracks);
  ASSERT_TRUE(hw.ok()) << hw.runs[0].result.error;
  ASSERT_EQ(hw.runs[0].result.samples, 10000);

  const Eigen::VectorXd qh = q_of(hw.runs[0]);
  const double max_diff = (qs - qh).cwiseAbs().maxCoeff() * kDeg;
  const double rms_diff = std::sqrt((qs - qh).squaredNorm() / qs.size()) * kDeg;
  const json& sh = hw.summary["step"]["nonlinear"];
  const json& t = hw.summary["hardware"]["timing"];
  const json& r = hw.summary["hardware"]["rig"];
  std::printf("sim vs rig: max |dq| %.4f deg, rms %.4f deg; rise %.4f / %.4f s, settling %.4f / %.4f s, "
              "overshoot %.2f / %.2f %%, peak torque %.2f / %.2f N.m\n",
              max_diff, rms_diff, ss["rise_time_s"].get<double>(), sh["rise_time_s"].get<double>(),
              ss["settling_time_s"].get<double>(), sh["settling_time_s"].get<double>(),
              ss["overshoot_percent"].get<double>(), sh["overshoot_percent"].get<double>(),
              ss["peak_abs_torque"].get<double>(), sh["peak_abs_torque"].get<double>());
  std::printf("timing: %ld periods, %ld overruns, jitter p50 %.1f p99 %.1f max %.1f us, compute p99 %.1f us; "
              "rig: %ld accepted, %ld lost, %ld repeats\n",
              t["periods"].get<long>(), t["overruns"].get<long>(), t["jitter_p50_s"].get<double>() * 1e6,
              t["jitter_p99_s"].get<double>() * 1e6, t["jitter_max_s"].get<double>() * 1e6,
              t["compute_p99_s"].get<double>() * 1e6, r["sensor_accepted"].get<long>(), r["lost"].get<long>(),
              r["repeats"].get<long>());
  EXPECT_LT(max_diff, 0.5);
  EXPECT_NEAR(sh["rise_time_s"].get<double>(), ss["rise_time_s"].get<double>(), 0.02);
  EXPECT_NEAR(sh["overshoot_percent"].get<double>(), ss["overshoot_percent"].get<double>(), 5.0);
  EXPECT_LT(std::abs(sh["final_error_deg"].get<double>()), 0.05);
  EXPECT_EQ(r["refused_mac"].get<long>(), 0);
  EXPECT_EQ(r["refused_window"].get<long>(), 0);
  EXPECT_TRUE(hw.summary["hardware"]["authenticated"].get<bool>());
  EXPECT_EQ(r["refused_replay"].get<long>(), 0);
  EXPECT_EQ(t["periods"].get<long>(), 10000);
}

TEST(HardwareLoop, FivePercentSensorLossKeepsControl) {
  const json c = experiment(4.0);
  RigFaults f;
  f.loss = 0.05;
  f.seed = 7;
  const auto tracks = [](const ExperimentResult& hw) {
    const json& sh = hw.summary["step"]["nonlinear"];
    return std::abs(sh["final_error_deg"].get<double>()) < 0.05 && sh["overshoot_percent"].get<double>() < 15.0;
  };
  std::unique_ptr<Emulator> emu;
  const ExperimentResult hw = run_unless_starved(c, f, emu, tracks);
  ASSERT_TRUE(hw.ok()) << hw.runs[0].result.error;
  const json& r = hw.summary["hardware"]["rig"];
  const json& sh = hw.summary["step"]["nonlinear"];
  const double lost = r["lost"].get<double>() / (r["lost"].get<double>() + r["sensor_accepted"].get<double>());
  std::printf("5 %% loss: %.2f %% of sensor packets lost, %ld repeats; rise %.4f s, overshoot %.2f %%, final error %.4f deg\n",
              100 * lost, r["repeats"].get<long>(), sh["rise_time_s"].get<double>(),
              sh["overshoot_percent"].get<double>(), sh["final_error_deg"].get<double>());
  EXPECT_NEAR(lost, 0.05, 0.02);
  EXPECT_LT(std::abs(sh["final_error_deg"].get<double>()), 0.05);
  EXPECT_LT(sh["overshoot_percent"].get<double>(), 15.0);
}

// Our watchdog (20 periods) is what this test times; the rig's own command watchdog is
// timed in ADeadHostTripsTheRigsWatchdog, and here it is set to 100 periods: CI once saw
// it trip 0.12 s into a run, long before the freeze (a VM stall of the emulator's thread,
// see tracking_options). A run that ends before the freeze was starved, not frozen: it
// is tried again on a fresh rig, at most three times.
TEST(HardwareLoop, AFrozenRigTripsOurWatchdogAndTheCommandsGoToZero) {
  const json c = experiment(5.0);
  std::unique_ptr<Emulator> emu_ptr;
  ExperimentResult hw;
  std::atomic<long> repeats_at_freeze{-1};
  for (int attempt = 1; attempt <= 3; ++attempt) {
    emu_ptr = std::make_unique<Emulator>(c);
    Emulator& em = *emu_ptr;
    HardwareRunOptions o = options(em);
    o.stale_periods = 20;
    o.rig_watchdog_periods = 100;
    repeats_at_freeze = -1;
    std::atomic<bool> done{false};
    std::thread freezer;
    o.on_connected = [&](NetworkRig& rig) {
      freezer = std::thread([&] {
        for (int k = 0; k < 50 && !done; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        if (done) return;
        RigFaults f;
        f.frozen = true;
        repeats_at_freeze = rig.stats().repeats;
        em.rig.set_faults(f);
      });
    };
    hw = run_experiment_on_rig(c, FLEXLAB_CONFIG_DIR, o);
    done = true;
    if (freezer.joinable()) freezer.join();
    if (repeats_at_freeze.load() >= 0) break;
    std::printf("attempt %d ended before the freeze (%s)%s\n", attempt, hw.runs[0].result.error.c_str(),
                attempt < 3 ? ": once more" : "");
  }
  Emulator& emu = *emu_ptr;
  ASSERT_FALSE(hw.ok());
  ASSERT_GE(repeats_at_freeze.load(), 0) << "every attempt ended before the freeze: " << hw.runs[0].result.error;
  const std::string error = hw.runs[0].result.error;
  EXPECT_NE(error.find("rig.watchdog"), std::string::npos) << error;
  // Our periods that found no new packet after the freeze: the watchdog's 20 (± the
  // period the freeze fell in and the last one's phase).
  const long silent = hw.summary["hardware"]["rig"]["repeats"].get<long>() - repeats_at_freeze.load();
  std::printf("frozen after %ld periods of the run; %ld silent periods until: %s\n", hw.runs[0].result.samples,
              silent, error.c_str());
  EXPECT_LE(silent, 20 + 2);
  EXPECT_GE(silent, 20 - 2);
  // Thawed, the rig reads what we sent last: disarmed, zero torque.
  RigFaults thaw;
  emu.rig.set_faults(thaw);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const RigEmulatorStats s = emu.rig.stats();
  EXPECT_FALSE(s.armed);
  ASSERT_EQ(s.last_torque.size(), 1u);
  EXPECT_EQ(s.last_torque[0], 0.0);
}

TEST(HardwareLoop, ADeadHostTripsTheRigsWatchdog) {
  Emulator emu(experiment(1.0));
  NetworkRigConfig nc;
  nc.url = emu.url();
  nc.key = lab_key();
  nc.rig_watchdog_periods = 10;
  nc.stale_periods = 1000;
  auto host = std::make_unique<NetworkRig>(nc);
  host->arm();
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(1, 0.0);
  for (int i = 0; i < 50; ++i) {  // 50 periods of commands…
    host->read();
    host->write(tau, {});
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(emu.rig.stats().armed);
  const long last = emu.rig.stats().periods;  // …then the host dies without a word
  long tripped_at = -1;
  for (int i = 0; i < 200 && tripped_at < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const RigEmulatorStats s = emu.rig.stats();
    if (s.watchdog_trips > 0) tripped_at = s.periods;
  }
  ASSERT_GE(tripped_at, 0) << "the rig's watchdog never tripped";
  const RigEmulatorStats s = emu.rig.stats();
  std::printf("host silent from rig period %ld; the rig's watchdog tripped at %ld\n", last, tripped_at);
  EXPECT_LE(tripped_at - last, 10 + 3);
  EXPECT_FALSE(s.armed);
  EXPECT_NE(s.status & rigproto::kStatusWatchdog, 0u);
  EXPECT_EQ(s.last_torque[0], 0.0);
}

TEST(HardwareLoop, EstopStopsTheMotorWithinOnePeriod) {
  const json c = experiment(5.0);
  Emulator emu(c);
  HardwareRunOptions o = options(emu);
  // The rig names the period whose drain latched the e-stop (estop_period); the press
  // is the period the rig had published when estop() returned (the packet is in the
  // rig's socket then). That published count lags the rig by up to one period, so
  // "the next drain" is at most 2 on from it; a poller's own delays do not count.
  std::atomic<long> pressed_at{-1};
  std::thread button;
  o.on_connected = [&](NetworkRig& rig) {
    button = std::thread([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // in the step's transient
      rig.estop();  // e.g. the REST thread
      pressed_at = emu.rig.stats().periods;
    });
  };
  const ExperimentResult hw = run_experiment_on_rig(c, FLEXLAB_CONFIG_DIR, o);
  button.join();
  ASSERT_FALSE(hw.ok());
  EXPECT_NE(hw.runs[0].result.error.find("e-stop"), std::string::npos) << hw.runs[0].result.error;
  // The rig drains its socket on its own thread: on a loaded machine it may latch the
  // e-stop after the host's run has returned (CI saw −1 here once). Which period it
  // latched in is the rig's own count, whenever we look.
  for (int i = 0; i < 500 && emu.rig.stats().estop_period < 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const RigEmulatorStats s = emu.rig.stats();
  ASSERT_GE(s.estop_period, 0);
  std::printf("e-stop pressed at rig period %ld, latched at %ld\n", pressed_at.load(), s.estop_period);
  EXPECT_LE(s.estop_period - pressed_at, 2);
  EXPECT_FALSE(s.armed);
  EXPECT_NE(s.status & rigproto::kStatusEstop, 0u);
  EXPECT_EQ(s.last_torque[0], 0.0);
}

TEST(HardwareLoop, NoArmNoRunAndNoRigAClearError) {
  const json c = experiment(1.0);
  HardwareRunOptions o;
  o.url = "udp://127.0.0.1:9";
  o.key = lab_key();
  EXPECT_THROW(run_experiment_on_rig(c, FLEXLAB_CONFIG_DIR, o), std::invalid_argument);  // --arm missing
  o.arm = true;
  try {
    run_experiment_on_rig(c, FLEXLAB_CONFIG_DIR, o);
    FAIL() << "ran on no rig";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no answer to HELLO"), std::string::npos) << e.what();
  }
}

}  // namespace hardware_loop_test
}  // namespace flexlab
