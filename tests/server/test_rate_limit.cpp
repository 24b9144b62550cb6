// RateLimiter (server/rate_limit.h): a token bucket driven by explicit time
// points: the burst, the refusal after it, the refill, the long-run rate.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "server/rate_limit.h"

using namespace flexlab;

namespace test_rate_limit {

using Clock = std::chrono::steady_clock;

Clock::time_point at(double seconds) {
  return Clock::time_point{} + std::chrono::hours(1) +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

std::string error_of(double rate, int burst) {
  try {
    RateLimiter r(rate, burst);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<accepted>";
}

TEST(RateLimit, ConstructorChecks) {
  EXPECT_EQ(error_of(0, 1).rfind("rate_per_second:", 0), 0u);
  EXPECT_EQ(error_of(-1, 1).rfind("rate_per_second:", 0), 0u);
  EXPECT_EQ(error_of(std::numeric_limits<double>::quiet_NaN(), 1).rfind("rate_per_second:", 0), 0u);
  EXPECT_EQ(error_of(std::numeric_limits<double>::infinity(), 1).rfind("rate_per_second:", 0), 0u);
  EXPECT_EQ(error_of(1, 0).rfind("burst:", 0), 0u);
  EXPECT_EQ(error_of(1, -3).rfind("burst:", 0), 0u);
  EXPECT_EQ(error_of(0.001, 1), "<accepted>");
  const RateLimiter r(5, 3);
  EXPECT_EQ(r.rate(), 5.0);
  EXPECT_EQ(r.burst(), 3);
}

TEST(RateLimit, BurstThenRefusedThenRefilled) {
  for (const double rate : {1.0, 3.0, 20.0, 0.7}) {
    for (const int burst : {1, 5, 30}) {
      RateLimiter r(rate, burst);
      const double t0 = 10.0;
      for (int i = 0; i < burst; ++i) EXPECT_TRUE(r.allow(at(t0))) << rate << " " << burst << " #" << i;
      EXPECT_FALSE(r.allow(at(t0))) << rate << " " << burst;
      EXPECT_NEAR(r.retry_after(at(t0)), 1.0 / rate, 1e-9);
      // Just before the token is back: still refused; the wait shrinks.
      EXPECT_FALSE(r.allow(at(t0 + 0.5 / rate)));
      EXPECT_NEAR(r.retry_after(at(t0 + 0.5 / rate)), 0.5 / rate, 1e-9);
      // 1/rate s after the burst: exactly one more passes.
      EXPECT_EQ(r.retry_after(at(t0 + 1.0 / rate)), 0.0);
      EXPECT_TRUE(r.allow(at(t0 + 1.0 / rate))) << rate << " " << burst;
      EXPECT_FALSE(r.allow(at(t0 + 1.0 / rate)));
    }
  }
}

TEST(RateLimit, IdleTimeRefillsAtMostTheBurst) {
  RateLimiter r(2, 4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.allow(at(0)));
  EXPECT_FALSE(r.allow(at(0)));
  // A long idle gives back the burst, not more.
  int passed = 0;
  while (r.allow(at(1000))) ++passed;
  EXPECT_EQ(passed, 4);
  // Refused calls take nothing: many refusals do not delay the next token.
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(r.allow(at(1000.1)));
  EXPECT_TRUE(r.allow(at(1000.5)));
}

TEST(RateLimit, TimeGoingBackIsIgnored) {
  RateLimiter r(1, 1);
  EXPECT_TRUE(r.allow(at(100)));
  EXPECT_FALSE(r.allow(at(50)));   // earlier than seen: no refill, no underflow
  EXPECT_FALSE(r.allow(at(100.5)));
  EXPECT_TRUE(r.allow(at(101)));
}

TEST(RateLimit, LongRunRateOverThousandSeconds) {
  // A client that asks every millisecond gets rate per second, plus the initial burst.
  for (const double rate : {0.5, 7.0, 30.0, 100.0}) {
    const int burst = 10;
    RateLimiter r(rate, burst);
    long passed = 0;
    const long steps = 1000 * 1000;  // 1000 s of 1 ms
    for (long i = 0; i <= steps; ++i) passed += r.allow(at(static_cast<double>(i) * 1e-3)) ? 1 : 0;
    const double expected = rate * 1000.0 + burst;
    EXPECT_LE(std::abs(static_cast<double>(passed) - expected), 1.0) << rate << ": " << passed;
  }
  // Asking exactly at the refill instants loses nothing either.
  RateLimiter r(3, 1);
  long passed = 0;
  for (long i = 0; i <= 3000; ++i) passed += r.allow(at(static_cast<double>(i) / 3.0)) ? 1 : 0;
  EXPECT_EQ(passed, 3001);
}

}  // namespace test_rate_limit
