// RealTimeClock: the real-time Loop's clock, with per-period timing statistics.
//
// Paces simulated time at `speed` simulated seconds per wall second (1 = real time):
// wait_until(t) sleeps until the absolute deadline wall_start + (t − t_start) / speed
// on CLOCK_MONOTONIC with
// clock_nanosleep(TIMER_ABSTIME) (retried on EINTR), so errors never accumulate and
// it never returns before the deadline. A deadline already passed when wait_until
// is called is an overrun: it does not sleep (behind schedule it catches up).
// Every call to wait_until is one period, and it records, in seconds:
//   jitter   wake-up lateness: CLOCK_MONOTONIC after clock_nanosleep returns −
//            the deadline (≥ 0); only periods that slept (not overruns)
//   compute  from the previous wake-up (or start()) to this wait_until call: the
//            control period's own work
// Percentiles come from LogHistogram below; maxima are exact. start() resets them.
// Threads: one thread calls start() and wait_until() (the loop's); timing() and
// overruns() may be called from any thread meanwhile. The counters and bins are
// relaxed atomics written by that one thread: each figure read is a value it
// really had, but a read racing a period may mix that period's counts with the
// previous one's (periods and overruns off by one), and a read racing start() may
// mix old and new counts. The wait path (wait_until) does not allocate.
// apply_realtime() asks for SCHED_FIFO on the calling thread and mlockall; it
// reports what was granted and never fails hard when it is not permitted.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "hardware/clock.h"

namespace flexlab {

/// Counts of durations [s] in fixed log-spaced bins: 20 per decade from 1 µs to 1 s
/// (each bin 10^(1/20) ≈ 1.122 times wider than the one below, i.e. 12.2 %), plus one
/// bin below 1 µs and one at or above 1 s; no allocation after construction.
/// Resolution: a percentile is the geometric centre of the bin holding the
/// nearest-rank sample, so between 1 µs and 1 s it is within a factor 10^(1/40) ≈
/// 1.059 (±6 %) of that sample; below 1 µs it reads 0.5 µs, at or above 1 s the
/// maximum; never more than the maximum. One writer (add, reset), any readers.
class LogHistogram {
 public:
  static constexpr int bins_per_decade = 20;
  static constexpr int decades = 6;
  static constexpr double lowest = 1e-6;  // [s] the lower edge of the first log bin
  static constexpr double highest = 1.0;  // [s] the upper edge of the last log bin
  static constexpr int log_bins = bins_per_decade * decades;
  static constexpr int bins = log_bins + 2;  // + below lowest + at or above highest

  LogHistogram();

  /// Counts one duration [s] (negative counts as 0).
  void add(double seconds);
  void reset();

  /// Samples counted.
  long count() const;
  /// Largest sample [s] (exact; 0 when empty).
  double max() const;
  /// The p-quantile [s] by nearest rank (p in [0, 1]; 0 when empty), to the resolution above.
  double percentile(double p) const;
  /// Bin i's range [lower edge, upper edge) [s]; bin 0 is [0, lowest), the last [highest, ∞).
  double lower_edge(int i) const;
  double upper_edge(int i) const;

 private:
  int bin_of(double seconds) const;

  std::array<double, log_bins + 1> edges_{};  // edges_[j] = lowest · 10^(j / bins_per_decade)
  std::array<std::atomic<long>, bins> counts_{};
  std::atomic<double> max_{0.0};
};

/// One run's timing since start(); durations [s].
struct TimingStats {
  long periods = 0;   // wait_until calls
  long wakeups = 0;   // of them, the ones that slept or overran (periods, unless a caller batches them)
  long overruns = 0;  // deadlines already passed at the call (no sleep)
  double jitter_p50 = 0.0, jitter_p99 = 0.0, jitter_max = 0.0;
  double compute_p50 = 0.0, compute_p99 = 0.0, compute_max = 0.0;
};

class RealTimeClock : public Clock {
 public:
  /// speed: simulated seconds per wall second, finite and > 0 (std::invalid_argument otherwise).
  explicit RealTimeClock(double speed = 1.0);

  void start(double t) override;
  void wait_until(double t) override;
  long overruns() const override { return overruns_.load(std::memory_order_relaxed); }
  /// Re-anchors: simulated time t is due now; the statistics go on.
  void restart(double t);
  /// Sets the speed (as in the constructor) from the next start() or restart().
  void set_speed(double speed);
  double speed() const { return speed_; }
  /// How late [wall s] the last wait_until was called after its deadline (0 if it slept).
  double behind() const { return behind_; }
  /// From any thread: the wait under way, and every later one, return at once (a
  /// long period at a slow speed must not hold up the thread that stops its loop).
  /// Waits longer than kWaitSlice are slept in slices of it to notice.
  void interrupt() { interrupted_.store(true); }
  static constexpr double kWaitSlice = 0.02;  // [wall s]

  /// The statistics since start() (any thread; see above).
  TimingStats timing() const;

 private:
  double speed_ = 1.0, next_speed_ = 1.0;
  double behind_ = 0.0;
  double t_start_ = 0.0;
  std::int64_t wall_start_ns_ = 0;  // CLOCK_MONOTONIC at start() [ns]
  std::int64_t last_wake_ns_ = 0;   // when the previous wait_until returned [ns]
  bool started_ = false;
  std::atomic<bool> interrupted_{false};
  std::atomic<long> periods_{0};
  std::atomic<long> overruns_{0};
  LogHistogram jitter_;
  LogHistogram compute_;
};

/// What to ask of the OS for the loop's thread.
struct RealTimeOptions {
  bool sched_fifo = false;   // SCHED_FIFO for the calling thread
  int priority = 80;         // its SCHED_FIFO priority (Linux: 1 … 99)
  bool lock_memory = false;  // mlockall(MCL_CURRENT | MCL_FUTURE): no page faults later
};

/// What was granted.
struct RealTimeSetup {
  bool sched_fifo = false;     // the calling thread now runs SCHED_FIFO
  int priority = 0;            // at this priority (0 when it does not)
  bool memory_locked = false;  // mlockall succeeded
  std::string note;            // one line: what was granted, or why not and how to grant it
};

/// Applies the options to the calling thread (the scheduling policy) and the process
/// (the memory lock). Never throws for a refusal (EPERM, an out-of-range priority,
/// RLIMIT_MEMLOCK): what was not granted is left as it was and the note says why, e.g.
/// "SCHED_FIFO not permitted (EPERM): running SCHED_OTHER; grant CAP_SYS_NICE or set
/// rtprio in limits.conf".
RealTimeSetup apply_realtime(const RealTimeOptions& options);

}  // namespace flexlab
