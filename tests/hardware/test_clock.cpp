// Clocks: a BatchClock never waits; a RealTimeClock at any speed never lets simulated
// time run ahead of speed × wall time, and counts missed deadlines (its timing
// statistics: realtime_test_clock.cpp). Only lower bounds on elapsed time are
// checked (a loaded machine is slower, never faster).
#include "hardware/clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "control/open_loop.h"
#include "hardware/loop.h"
#include "hardware/realtime_clock.h"
#include "hardware/sim_rig.h"
#include "tests/hardware/test_plants.h"

namespace flexlab {
namespace test_clock {

using steady = std::chrono::steady_clock;

double seconds_since(steady::time_point t) {
  return std::chrono::duration<double>(steady::now() - t).count();
}

TEST(RealTimeClock, PacesTheLoopAtItsSpeed) {
  auto clock = std::make_shared<RealTimeClock>(10.0);
  Loop loop({.rig = std::make_shared<SimRig>(test::free_mass(1.0)),
             .controller = std::make_shared<OpenLoopController>(1),
             .scenario = {.duration = 0.2, .Ts = 0.01},
             .clock = clock});
  const auto t0 = steady::now();
  while (loop.step()) {
  }  // as the live server will drive it
  const double elapsed = seconds_since(t0);
  ASSERT_TRUE(loop.result().ok) << loop.result().error;
  EXPECT_EQ(loop.result().samples, 20);
  // 0.2 s simulated at 10× is 0.02 s of wall time; it can never be less.
  EXPECT_GE(elapsed, 0.02 * 0.99);
}

TEST(RealTimeClock, CountsOverrunsAndHowFarBehind) {
  // A rig that takes longer than a period to advance misses every deadline.
  class SlowRig : public SimRig {
   public:
    using SimRig::SimRig;
    void advance_to(double t) override {
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
      SimRig::advance_to(t);
    }
  };
  auto clock = std::make_shared<RealTimeClock>(1.0);
  Loop loop({.rig = std::make_shared<SlowRig>(test::free_mass(1.0)),
             .controller = std::make_shared<OpenLoopController>(1),
             .scenario = {.duration = 0.005, .Ts = 0.001},
             .clock = clock});
  const LoopResult r = loop.run_batch();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.overruns, 5);
  EXPECT_EQ(clock->overruns(), 5);
  EXPECT_GT(clock->behind(), 0.002 * 5 - 0.001);  // 5 periods of 3 ms for 1 ms each
}

TEST(RealTimeClock, SpeedRestartAndStart) {
  RealTimeClock clock(2.0);
  clock.start(10.0);
  auto t0 = steady::now();
  clock.wait_until(10.02);  // 0.01 s of wall time at 2×
  EXPECT_GE(seconds_since(t0), 0.01 * 0.99);
  EXPECT_EQ(clock.overruns(), 0);
  clock.wait_until(10.0);  // already past: an overrun, no wait
  EXPECT_EQ(clock.overruns(), 1);
  EXPECT_GT(clock.behind(), 0.0);
  clock.set_speed(0.5);  // from the next restart
  clock.restart(20.0);   // e.g. after a pause: the statistics go on
  EXPECT_EQ(clock.overruns(), 1);
  EXPECT_EQ(clock.behind(), 0.0);
  t0 = steady::now();
  clock.wait_until(20.01);  // 0.02 s of wall time at 0.5×
  EXPECT_GE(seconds_since(t0), 0.02 * 0.99);
  EXPECT_EQ(clock.timing().periods, 3);
  clock.start(30.0);  // a new run: statistics reset
  EXPECT_EQ(clock.overruns(), 0);
  EXPECT_EQ(clock.timing().periods, 0);
  EXPECT_THROW(RealTimeClock(0.0), std::invalid_argument);
  EXPECT_THROW(RealTimeClock(-1.0), std::invalid_argument);
  EXPECT_THROW(clock.set_speed(NAN), std::invalid_argument);
}

TEST(BatchClock, NeverWaits) {
  BatchClock clock;
  clock.start(0.0);
  clock.wait_until(1e9);
  EXPECT_EQ(clock.overruns(), 0);
}

}  // namespace test_clock
}  // namespace flexlab
