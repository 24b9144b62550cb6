#include "server/rate_limit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace flexlab {

namespace {
// Time points are whole nanoseconds, so "1/rate s later" may come a fraction of a
// nanosecond early; a token short by less than this counts as whole (the deficit
// is carried, so the long-run rate is unchanged).
constexpr double kTokenSlack = 1e-6;
}  // namespace

RateLimiter::RateLimiter(double rate_per_second, int burst)
    : rate_(rate_per_second), burst_(burst), tokens_(burst) {
  if (!std::isfinite(rate_per_second) || rate_per_second <= 0) {
    throw std::invalid_argument("rate_per_second: must be a finite number > 0, got " + std::to_string(rate_per_second));
  }
  if (burst < 1) {
    throw std::invalid_argument("burst: must be >= 1, got " + std::to_string(burst));
  }
}

void RateLimiter::refill(Clock::time_point now) {
  if (!started_) {
    started_ = true;
    last_ = now;
    return;
  }
  if (now <= last_) return;
  const double dt = std::chrono::duration<double>(now - last_).count();
  tokens_ = std::min(static_cast<double>(burst_), tokens_ + dt * rate_);
  last_ = now;
}

bool RateLimiter::allow(Clock::time_point now) {
  refill(now);
  if (tokens_ < 1.0 - kTokenSlack) return false;
  tokens_ -= 1.0;
  return true;
}

double RateLimiter::retry_after(Clock::time_point now) {
  refill(now);
  return tokens_ >= 1.0 - kTokenSlack ? 0.0 : (1.0 - tokens_) / rate_;
}

}  // namespace flexlab
