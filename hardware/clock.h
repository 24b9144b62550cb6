// Clock: how the Loop paces simulated time against the wall.
//
// After each control period the Loop calls wait_until(t_{k+1}) with the rig time
// [s] the period ended at. BatchClock never waits (a batch run: as fast as
// possible). RealTimeClock (hardware/realtime_clock.h) keeps t_sim = t_start +
// speed · (wall time since start) by absolute deadlines, with timing statistics:
// live sessions, hardware runs and the rig emulator use it.
#pragma once

#include <cstdint>

namespace flexlab {

/// CLOCK_MONOTONIC [ns]: the time base of the real-time clock and the rig protocol.
std::uint64_t monotonic_ns();

class Clock {
 public:
  virtual ~Clock() = default;
  /// Starts (or restarts, e.g. after a pause) pacing at simulated time t [s].
  virtual void start(double t) = 0;
  /// Returns no earlier than simulated time t is due.
  virtual void wait_until(double t) = 0;
  /// Deadlines found already passed since start().
  virtual long overruns() const { return 0; }
};

class BatchClock : public Clock {
 public:
  void start(double) override {}
  void wait_until(double) override {}
};

}  // namespace flexlab
