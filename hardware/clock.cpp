#include "hardware/clock.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

namespace flexlab {

WallClock::WallClock(double speed) : speed_(speed) {
  if (!std::isfinite(speed) || speed <= 0.0) {
    throw std::invalid_argument("wall_clock.speed: must be finite and > 0, got " +
                                std::to_string(speed));
  }
}

void WallClock::start(double t) {
  t_start_ = t;
  wall_start_ = clock::now();
  started_ = true;
  overruns_ = 0;
  max_lateness_ = 0.0;
}

void WallClock::wait_until(double t) {
  if (!started_) start(t);
  const auto deadline =
      wall_start_ + std::chrono::duration_cast<clock::duration>(
                        std::chrono::duration<double>((t - t_start_) / speed_));
  const auto now = clock::now();
  if (now > deadline) {
    ++overruns_;
    const double late = std::chrono::duration<double>(now - deadline).count();
    if (late > max_lateness_) max_lateness_ = late;
    return;
  }
  std::this_thread::sleep_until(deadline);
}

}  // namespace flexlab
