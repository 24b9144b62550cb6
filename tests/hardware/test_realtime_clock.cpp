// RealTimeClock: never returns before a deadline, counts overruns and the period's
// compute time, its histogram's percentiles, timing() read while it runs, no
// allocation on the wait path, the Loop's use; apply_realtime never fails hard.
// Only lower bounds on elapsed time and exact counts are checked (a loaded machine
// is slower, never faster): no assertion on how small the jitter is.
#include "hardware/realtime_clock.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "control/open_loop.h"
#include "hardware/loop.h"
#include "hardware/sim_rig.h"
#include "tests/hardware/test_plants.h"
#include "tests/malloc_counter.h"

namespace flexlab {
namespace test_realtime_clock {

using steady = std::chrono::steady_clock;

double seconds_since(steady::time_point t) {
  return std::chrono::duration<double>(steady::now() - t).count();
}

void busy_for(std::chrono::microseconds d) {
  const auto t0 = steady::now();
  while (steady::now() - t0 < d) {
  }
}

const double bin_ratio = std::pow(10.0, 1.0 / LogHistogram::bins_per_decade);

TEST(RealTimeClock, NeverReturnsBeforeItsDeadline) {
  RealTimeClock clock;
  const auto t0 = steady::now();  // before start(): every deadline here is ≤ the clock's
  clock.start(0.0);
  int early = 0;
  for (int k = 1; k <= 200; ++k) {
    clock.wait_until(k * 1e-3);
    if (steady::now() < t0 + std::chrono::microseconds(1000 * k)) ++early;
  }
  const double elapsed = seconds_since(t0);
  EXPECT_EQ(early, 0);
  EXPECT_GE(elapsed, 0.2);
  const TimingStats s = clock.timing();
  EXPECT_EQ(s.periods, 200);
  EXPECT_EQ(s.overruns, clock.overruns());
  EXPECT_LE(s.overruns, 200);
  EXPECT_GE(s.jitter_p50, 0.0);
  EXPECT_LE(s.jitter_p50, s.jitter_p99);
  EXPECT_LE(s.jitter_p99, s.jitter_max);
  EXPECT_GE(s.compute_p50, 0.0);
  EXPECT_LE(s.compute_p50, s.compute_p99);
  EXPECT_LE(s.compute_p99, s.compute_max);
}

TEST(RealTimeClock, AStartOffsetIsKeptAndStartResets) {
  RealTimeClock clock;
  const auto t0 = steady::now();
  clock.start(100.0);
  clock.wait_until(100.01);  // 10 ms after start
  EXPECT_GE(seconds_since(t0), 0.01);
  clock.wait_until(99.0);  // long past: an overrun, no sleep
  EXPECT_GE(clock.overruns(), 1);
  EXPECT_EQ(clock.timing().periods, 2);
  clock.start(5.0);  // e.g. after a pause
  EXPECT_EQ(clock.overruns(), 0);
  const TimingStats s = clock.timing();
  EXPECT_EQ(s.periods, 0);
  EXPECT_EQ(s.jitter_max, 0.0);
  EXPECT_EQ(s.compute_max, 0.0);
  EXPECT_THROW(clock.wait_until(NAN), std::invalid_argument);
}

TEST(RealTimeClock, ABusyPeriodIsAnOverrunAndItsComputeTime) {
  RealTimeClock clock;
  clock.start(0.0);
  clock.wait_until(1e-3);
  busy_for(std::chrono::milliseconds(5));  // the 2 ms deadline passes during it
  clock.wait_until(2e-3);
  EXPECT_GE(clock.overruns(), 1);
  // The wake-up at ≥ 1 ms plus ≥ 5 ms of work is past the 2 … 5 ms deadlines.
  clock.wait_until(3e-3);
  clock.wait_until(4e-3);
  clock.wait_until(5e-3);
  const TimingStats s = clock.timing();
  EXPECT_EQ(s.periods, 5);
  EXPECT_GE(s.overruns, 4);
  EXPECT_GE(s.compute_max, 5e-3);
  EXPECT_LE(s.compute_p99, s.compute_max);
}

TEST(RealTimeClock, TimingIsReadableWhileTheLoopRuns) {
  RealTimeClock clock;
  std::atomic<bool> done{false};
  std::thread loop([&] {
    clock.start(0.0);
    for (int k = 1; k <= 300; ++k) clock.wait_until(k * 1e-3);
    done = true;
  });
  long last = 0, reads = 0, went_back = 0, too_many = 0, bad = 0;
  while (!done) {
    const TimingStats s = clock.timing();
    if (s.periods < last) ++went_back;
    if (s.periods > 300) ++too_many;
    if (!(s.jitter_max >= 0.0 && s.compute_max >= 0.0 && std::isfinite(s.jitter_p99) &&
          std::isfinite(s.compute_p99))) {
      ++bad;
    }
    last = s.periods;
    ++reads;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  loop.join();
  EXPECT_GT(reads, 0);
  EXPECT_EQ(went_back, 0);
  EXPECT_EQ(too_many, 0);
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(clock.timing().periods, 300);
}

TEST(RealTimeClock, TheWaitPathDoesNotAllocate) {
#ifdef FLEXLAB_NO_MALLOC_COUNT
  GTEST_SKIP() << "malloc cannot be counted here";
#else
  RealTimeClock clock;
  clock.start(0.0);
  g_mallocs = 0;
  g_count_mallocs = true;
  for (int k = 1; k <= 20; ++k) {
    clock.wait_until(k * 1e-4);
    (void)clock.timing();
  }
  g_count_mallocs = false;
  EXPECT_EQ(g_mallocs, 0);
  EXPECT_EQ(clock.timing().periods, 20);
#endif
}

TEST(RealTimeClock, PacesTheLoopAsTheOtherClocks) {
  auto clock = std::make_shared<RealTimeClock>();
  Loop loop({.rig = std::make_shared<SimRig>(test::free_mass(1.0)),
             .controller = std::make_shared<OpenLoopController>(1),
             .scenario = {.duration = 0.05, .Ts = 0.001},
             .clock = clock});
  const auto t0 = steady::now();
  while (loop.step()) {
  }  // as the live server drives it
  const double elapsed = seconds_since(t0);
  ASSERT_TRUE(loop.result().ok) << loop.result().error;
  EXPECT_EQ(loop.result().samples, 50);
  EXPECT_GE(elapsed, 0.05);
  EXPECT_EQ(clock->timing().periods, 50);
  EXPECT_EQ(loop.result().overruns, clock->overruns());
}

TEST(LogHistogram, EdgesAreLogSpacedFromOneMicrosecondToOneSecond) {
  LogHistogram h;
  EXPECT_EQ(LogHistogram::bins, 122);
  EXPECT_EQ(h.lower_edge(0), 0.0);
  EXPECT_EQ(h.upper_edge(0), 1e-6);
  EXPECT_EQ(h.lower_edge(LogHistogram::bins - 1), 1.0);
  EXPECT_TRUE(std::isinf(h.upper_edge(LogHistogram::bins - 1)));
  for (int i = 1; i <= LogHistogram::log_bins; ++i) {
    EXPECT_NEAR(h.upper_edge(i) / h.lower_edge(i), bin_ratio, 1e-12) << i;
  }
  EXPECT_NEAR(h.upper_edge(20), 1e-5, 1e-18);  // a decade is 20 bins
}

TEST(LogHistogram, PercentilesOfKnownSamplesAreWithinOneBin) {
  // 1 … 1000 µs, shuffled: nearest-rank p50 = 500 µs, p99 = 990 µs, max 1000 µs.
  std::vector<double> samples;
  for (int i = 1; i <= 1000; ++i) samples.push_back(i * 1e-6);
  std::reverse(samples.begin(), samples.begin() + 500);
  LogHistogram h;
  EXPECT_EQ(h.percentile(0.5), 0.0);  // empty
  EXPECT_EQ(h.max(), 0.0);
  for (double v : samples) h.add(v);
  EXPECT_EQ(h.count(), 1000);
  EXPECT_EQ(h.max(), 1000 * 1e-6);
  const double p50 = h.percentile(0.5), p99 = h.percentile(0.99);
  EXPECT_GT(p50, 500e-6 / bin_ratio);
  EXPECT_LT(p50, 500e-6 * bin_ratio);
  EXPECT_GT(p99, 990e-6 / bin_ratio);
  EXPECT_LT(p99, 990e-6 * bin_ratio);
  EXPECT_LE(h.percentile(1.0), h.max());
  EXPECT_GT(h.percentile(1.0), 1000e-6 / bin_ratio);
  EXPECT_LE(h.percentile(0.0), h.percentile(0.001));
  h.reset();
  EXPECT_EQ(h.count(), 0);
  EXPECT_EQ(h.max(), 0.0);
}

TEST(LogHistogram, SpreadOverDecadesAndOutOfRange) {
  // 10^-6 … 10^-1 s log-uniformly: the p-quantile is about 10^(−6 + 5p).
  LogHistogram h;
  const int n = 5001;
  for (int i = 0; i < n; ++i) h.add(std::pow(10.0, -6.0 + 5.0 * i / (n - 1)));
  for (double p : {0.1, 0.25, 0.5, 0.9, 0.99}) {
    const double truth = std::pow(10.0, -6.0 + 5.0 * p);
    EXPECT_GT(h.percentile(p), truth / (bin_ratio * bin_ratio)) << p;
    EXPECT_LT(h.percentile(p), truth * bin_ratio * bin_ratio) << p;
  }
  LogHistogram out;
  out.add(-1.0);  // counts as 0
  out.add(1e-7);  // below the range
  out.add(2e-7);
  out.add(5.0);  // above it
  EXPECT_EQ(out.count(), 4);
  EXPECT_EQ(out.max(), 5.0);
  EXPECT_EQ(out.percentile(0.5), 0.5e-6);  // the bin below 1 µs
  EXPECT_EQ(out.percentile(1.0), 5.0);     // the bin above 1 s reads the maximum
}

TEST(ApplyRealtime, ReportsWhatWasGrantedAndNeverThrows) {
  // On its own thread: whatever scheduling it gets ends with that thread.
  RealTimeSetup setup, out_of_range, nothing;
  int policy = -1;
  sched_param param{};
  std::thread t([&] {
    nothing = apply_realtime({});
    out_of_range = apply_realtime({.sched_fifo = true, .priority = 1000});
    setup = apply_realtime({.sched_fifo = true, .priority = 10, .lock_memory = true});
    pthread_getschedparam(pthread_self(), &policy, &param);
  });
  t.join();
  if (setup.memory_locked) munlockall();

  EXPECT_FALSE(nothing.sched_fifo);
  EXPECT_FALSE(nothing.memory_locked);
  EXPECT_EQ(nothing.note,
            "SCHED_OTHER (SCHED_FIFO not requested); memory not locked (not requested)");

  EXPECT_FALSE(out_of_range.sched_fifo);
  EXPECT_EQ(out_of_range.priority, 0);
  EXPECT_NE(out_of_range.note.find("out of range"), std::string::npos) << out_of_range.note;
  EXPECT_NE(out_of_range.note.find("running SCHED_OTHER"), std::string::npos);

  // Granted or not depends on the machine (root, CAP_SYS_NICE, rtprio, memlock); either
  // way the result says so and matches what the thread got.
  EXPECT_FALSE(setup.note.empty());
  if (setup.sched_fifo) {
    EXPECT_EQ(policy, SCHED_FIFO);
    EXPECT_EQ(param.sched_priority, 10);
    EXPECT_EQ(setup.priority, 10);
    EXPECT_NE(setup.note.find("SCHED_FIFO priority 10"), std::string::npos) << setup.note;
  } else {
    EXPECT_EQ(policy, SCHED_OTHER);
    EXPECT_EQ(setup.priority, 0);
    EXPECT_NE(setup.note.find("running SCHED_OTHER"), std::string::npos) << setup.note;
  }
  if (!setup.memory_locked) {
    EXPECT_NE(setup.note.find("memory not locked"), std::string::npos) << setup.note;
  }
}

}  // namespace test_realtime_clock
}  // namespace flexlab
