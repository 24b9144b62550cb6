// RateLimiter: a token bucket for client commands (e.g. the messages of one
// WebSocket session). The bucket holds at most `burst` tokens and refills at
// `rate` tokens per second; each allowed event takes one token. It starts full,
// so `burst` events pass at once, then one every 1/rate s on average.
//
// Time is passed in (steady_clock time points), so tests need no sleeping. A
// time point earlier than the latest one seen is treated as that latest one
// (the clock is monotonic; this only guards against callers mixing them up).
//
// Not thread-safe: one limiter belongs to one session strand; guard it with a
// mutex if several threads share it.
#pragma once

#include <chrono>

namespace flexlab {

class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;

  /// rate_per_second > 0 (finite), burst >= 1. Throws
  /// std::invalid_argument naming the field ("rate_per_second: …", "burst: …").
  RateLimiter(double rate_per_second, int burst);

  /// Takes one token if there is one: true; otherwise false (nothing taken).
  bool allow(Clock::time_point now);
  /// Seconds from `now` until allow() would pass (0 when it would pass now).
  double retry_after(Clock::time_point now);

  double rate() const { return rate_; }
  int burst() const { return burst_; }

 private:
  void refill(Clock::time_point now);

  double rate_;
  int burst_;
  double tokens_;  // may be a hair below 0 (see kTokenSlack)
  Clock::time_point last_{};
  bool started_ = false;
};

}  // namespace flexlab
