// Real-time jitter: a RealTimeClock pacing an empty loop body for S seconds at a
// period of P µs (default 10 s at 1 kHz) on this thread, then its TimingStats:
// periods, overruns, wake-up jitter and compute time (p50, p99, max) in µs.
// --fifo asks for SCHED_FIFO (priority 80), --mlock for mlockall; what was granted
// is printed (not permitted is reported, never fatal).
//
//   build/tests/flexlab_rt_jitter [--seconds 10] [--period-us 1000] [--fifo] [--mlock]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hardware/realtime_clock.h"

using namespace flexlab;

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: flexlab_rt_jitter [--seconds S] [--period-us P] [--fifo] [--mlock]\n");
}

/// A duration [s] in µs, or "<1" when the histogram's bin below 1 µs holds it.
void print_us(double seconds) {
  if (seconds < LogHistogram::lowest) {
    std::printf(" %9s us", "<1");
  } else {
    std::printf(" %9.1f us", seconds * 1e6);
  }
}

void print_row(const char* name, double p50, double p99, double max) {
  std::printf("%s  p50", name);
  print_us(p50);
  std::printf("   p99");
  print_us(p99);
  std::printf("   max %9.1f us\n", max * 1e6);
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  double period_us = 1000.0;
  RealTimeOptions options;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--seconds") == 0 && has_value) {
      seconds = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--period-us") == 0 && has_value) {
      period_us = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--fifo") == 0) {
      options.sched_fifo = true;
    } else if (std::strcmp(argv[i], "--mlock") == 0) {
      options.lock_memory = true;
    } else {
      usage();
      return 2;
    }
  }
  if (!(seconds > 0.0) || !(period_us > 0.0)) {
    usage();
    return 2;
  }
  const double period = period_us * 1e-6;
  const long n = static_cast<long>(seconds / period + 0.5);

  const RealTimeSetup setup = apply_realtime(options);
  std::printf("rt_jitter: %.3g s at %.6g Hz (period %.6g us, %ld periods), empty loop body\n",
              seconds, 1.0 / period, period_us, n);
  std::printf("setup: %s\n", setup.note.c_str());
  std::fflush(stdout);

  RealTimeClock clock;
  const auto wall0 = std::chrono::steady_clock::now();
  clock.start(0.0);
  for (long k = 1; k <= n; ++k) clock.wait_until(static_cast<double>(k) * period);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const TimingStats s = clock.timing();
  std::printf("wall     %.6f s\n", wall);
  std::printf("periods  %ld\n", s.periods);
  std::printf("overruns %ld\n", s.overruns);
  print_row("jitter ", s.jitter_p50, s.jitter_p99, s.jitter_max);
  print_row("compute", s.compute_p50, s.compute_p99, s.compute_max);
  std::printf("(p50/p99: log bins, 20 per decade from 1 us to 1 s, within +-6 %%; max exact)\n");
  return 0;
}
