// Clock: how the Loop paces simulated time against the wall.
//
// After each control period the Loop calls wait_until(t_{k+1}) with the rig time
// [s] the period ended at. BatchClock never waits (a batch run: as fast as
// possible). WallClock keeps t_sim = t_start + speed · (wall time since start):
// it sleeps until the absolute deadline wall_start + (t − t_start) / speed
// (std::this_thread::sleep_until on steady_clock, so errors never accumulate),
// and counts an overrun whenever a deadline has already passed when it is asked
// to wait for it. Behind schedule it does not sleep until it has caught up.
#pragma once

#include <chrono>

namespace flexlab {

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

class WallClock : public Clock {
 public:
  /// speed: simulated seconds per wall second (> 0; 1 = real time, 10 = ten times faster).
  /// Throws std::invalid_argument otherwise.
  explicit WallClock(double speed = 1.0);

  void start(double t) override;
  void wait_until(double t) override;
  long overruns() const override { return overruns_; }

  double speed() const { return speed_; }
  /// Largest lateness seen at a deadline [wall s] since start().
  double max_lateness() const { return max_lateness_; }

 private:
  using clock = std::chrono::steady_clock;
  double speed_;
  double t_start_ = 0.0;
  clock::time_point wall_start_{};
  bool started_ = false;
  long overruns_ = 0;
  double max_lateness_ = 0.0;
};

}  // namespace flexlab
