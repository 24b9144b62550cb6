#include "hardware/realtime_clock.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace flexlab {

namespace {

constexpr std::int64_t ns_per_s = 1'000'000'000;

std::int64_t now_ns() { return static_cast<std::int64_t>(monotonic_ns()); }

/// Sleeps until CLOCK_MONOTONIC reaches deadline_ns (absolute), through signals.
void sleep_until_ns(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / ns_per_s);
  ts.tv_nsec = static_cast<long>(deadline_ns % ns_per_s);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

double seconds_of(std::int64_t ns) { return static_cast<double>(ns) / 1e9; }

std::string errno_name(int e) {
  switch (e) {
    case EPERM:
      return "EPERM";
    case EINVAL:
      return "EINVAL";
    case ENOMEM:
      return "ENOMEM";
    case EAGAIN:
      return "EAGAIN";
    case ESRCH:
      return "ESRCH";
    default:
      return "errno " + std::to_string(e);
  }
}

}  // namespace

// LogHistogram ----------------------------------------------------------------

LogHistogram::LogHistogram() {
  for (int j = 0; j <= log_bins; ++j) {
    edges_[j] = lowest * std::pow(10.0, static_cast<double>(j) / bins_per_decade);
  }
  edges_[log_bins] = highest;
}

int LogHistogram::bin_of(double seconds) const {
  // Bin i (1 … log_bins) is [edges_[i−1], edges_[i]); upper_bound finds the first edge > seconds.
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), seconds);
  return static_cast<int>(it - edges_.begin());
}

void LogHistogram::add(double seconds) {
  if (!(seconds > 0.0)) seconds = 0.0;  // negative or NaN
  std::atomic<long>& c = counts_[bin_of(seconds)];
  c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  if (seconds > max_.load(std::memory_order_relaxed))
    max_.store(seconds, std::memory_order_relaxed);
}

void LogHistogram::reset() {
  for (auto& c : counts_) c.store(0, std::memory_order_relaxed);
  max_.store(0.0, std::memory_order_relaxed);
}

long LogHistogram::count() const {
  long n = 0;
  for (const auto& c : counts_) n += c.load(std::memory_order_relaxed);
  return n;
}

double LogHistogram::max() const { return max_.load(std::memory_order_relaxed); }

double LogHistogram::lower_edge(int i) const {
  return i <= 0 ? 0.0 : edges_[std::min(i, bins - 1) - 1];
}

double LogHistogram::upper_edge(int i) const {
  return i >= bins - 1 ? std::numeric_limits<double>::infinity() : edges_[std::max(i, 0)];
}

double LogHistogram::percentile(double p) const {
  // One pass over a copy, so the rank and the bins agree even while add() runs.
  std::array<long, bins> counts{};
  long n = 0;
  for (int i = 0; i < bins; ++i) {
    counts[i] = counts_[i].load(std::memory_order_relaxed);
    n += counts[i];
  }
  const double largest = max();
  if (n == 0) return 0.0;
  p = p > 0.0 ? std::min(p, 1.0) : 0.0;  // NaN reads as 0
  const long rank = std::max(1L, static_cast<long>(std::ceil(p * static_cast<double>(n))));
  long seen = 0;
  int i = 0;
  for (; i < bins; ++i) {
    seen += counts[i];
    if (seen >= rank) break;
  }
  double value = largest;
  if (i == 0) {
    value = 0.5 * lowest;
  } else if (i <= log_bins) {
    value = std::sqrt(edges_[i - 1] * edges_[i]);
  }
  return std::min(value, largest);
}

// RealTimeClock ---------------------------------------------------------------

RealTimeClock::RealTimeClock(double speed) {
  set_speed(speed);
  speed_ = next_speed_;
}

void RealTimeClock::set_speed(double speed) {
  if (!std::isfinite(speed) || speed <= 0.0) {
    throw std::invalid_argument("realtime_clock.speed: must be finite and > 0, got " + std::to_string(speed));
  }
  next_speed_ = speed;
}

void RealTimeClock::restart(double t) {
  speed_ = next_speed_;
  t_start_ = t;
  wall_start_ns_ = now_ns();
  last_wake_ns_ = wall_start_ns_;
  behind_ = 0.0;
  started_ = true;
}

void RealTimeClock::start(double t) {
  restart(t);
  jitter_.reset();
  compute_.reset();
  overruns_.store(0, std::memory_order_relaxed);
  periods_.store(0, std::memory_order_relaxed);
}

void RealTimeClock::wait_until(double t) {
  if (!started_) start(t);
  if (!std::isfinite(t)) throw std::invalid_argument("realtime_clock.wait_until: t must be finite");
  const std::int64_t now = now_ns();
  const std::int64_t deadline = wall_start_ns_ + std::llround((t - t_start_) / speed_ * 1e9);
  compute_.add(seconds_of(now - last_wake_ns_));
  behind_ = 0.0;
  if (now > deadline) {
    behind_ = seconds_of(now - deadline);
    last_wake_ns_ = now;
    overruns_.store(overruns_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  } else {
    // In slices when long: interrupt() is noticed within one (a 1 ms period is one sleep).
    const auto slice = static_cast<std::int64_t>(kWaitSlice * 1e9);
    while (!interrupted_.load(std::memory_order_relaxed)) {
      const std::int64_t next = now_ns() + slice;
      if (next >= deadline) {
        sleep_until_ns(deadline);
        break;
      }
      sleep_until_ns(next);
    }
    const std::int64_t woke = now_ns();
    jitter_.add(seconds_of(std::max<std::int64_t>(woke - deadline, 0)));
    last_wake_ns_ = woke;
  }
  periods_.store(periods_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

TimingStats RealTimeClock::timing() const {
  TimingStats s;
  s.periods = periods_.load(std::memory_order_relaxed);
  s.wakeups = s.periods;
  s.overruns = overruns_.load(std::memory_order_relaxed);
  s.jitter_p50 = jitter_.percentile(0.50);
  s.jitter_p99 = jitter_.percentile(0.99);
  s.jitter_max = jitter_.max();
  s.compute_p50 = compute_.percentile(0.50);
  s.compute_p99 = compute_.percentile(0.99);
  s.compute_max = compute_.max();
  return s;
}

// apply_realtime ----------------------------------------------------------------

namespace {

std::string apply_sched_fifo(const RealTimeOptions& options, RealTimeSetup& setup) {
  if (!options.sched_fifo) return "SCHED_OTHER (SCHED_FIFO not requested)";
  const int lo = sched_get_priority_min(SCHED_FIFO);
  const int hi = sched_get_priority_max(SCHED_FIFO);
  if (options.priority < lo || options.priority > hi) {
    return "SCHED_FIFO priority " + std::to_string(options.priority) + " out of range " +
           std::to_string(lo) + ".." + std::to_string(hi) + ": running SCHED_OTHER";
  }
  sched_param param{};
  param.sched_priority = options.priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);  // returns the error
  if (e == EPERM) {
    return "SCHED_FIFO not permitted (EPERM): running SCHED_OTHER; grant CAP_SYS_NICE or set "
           "rtprio in limits.conf";
  }
  if (e != 0) return "SCHED_FIFO failed (" + errno_name(e) + "): running SCHED_OTHER";
  setup.sched_fifo = true;
  setup.priority = options.priority;
  return "SCHED_FIFO priority " + std::to_string(options.priority);
}

std::string apply_memory_lock(const RealTimeOptions& options, RealTimeSetup& setup) {
  if (!options.lock_memory) return "memory not locked (not requested)";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    setup.memory_locked = true;
    return "memory locked (mlockall current and future)";
  }
  const int e = errno;
  if (e == EPERM) {
    return "mlockall not permitted (EPERM): memory not locked; grant CAP_IPC_LOCK or set memlock "
           "in limits.conf";
  }
  if (e == ENOMEM) {
    rlimit limit{};
    getrlimit(RLIMIT_MEMLOCK, &limit);
    const std::string bytes =
        limit.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(limit.rlim_cur) + " bytes";
    return "mlockall refused (ENOMEM, RLIMIT_MEMLOCK " + bytes +
           "): memory not locked; raise memlock in limits.conf or grant CAP_IPC_LOCK";
  }
  return "mlockall failed (" + errno_name(e) + "): memory not locked";
}

}  // namespace

RealTimeSetup apply_realtime(const RealTimeOptions& options) {
  RealTimeSetup setup;
  const std::string sched = apply_sched_fifo(options, setup);
  const std::string memory = apply_memory_lock(options, setup);
  setup.note = sched + "; " + memory;
  return setup;
}

}  // namespace flexlab
