// StepWatch: the step characteristics of a live mechanism session, step after step, as
// sisotool lists them. Fed every control period on the Loop's thread (allocation-free)
// with the time, the state drawn and the Loop's row; it records the stepped joint, its
// torque and the watched elastic DOFs from each change of that joint's reference.
//   A step starts when the reference changes after at least two periods at rest (a
//   ramp's period-by-period changes are one step, to its latest value); it is complete
//   when the next step starts or `window` seconds (5 s) after it began.
// The session thread takes a complete step's series after the period that completed it
// and turns it into the report of hardware/experiment/step_report.h — the figures `flexlab run`
// writes. Units: SI, angles [rad], t [s].
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "hardware/experiment/step_report.h"

namespace flexlab {

struct StepWatchConfig {
  int joint_state = -1;          // index in the state x of the stepped joint's angle
  std::size_t ref_column = 0;    // the row's index of that joint's reference (ref.<j>)
  std::size_t tau_column = 0;    // the row's index of its torque (tau.<j>)
  std::vector<std::pair<std::string, int>> vibration;  // elastic DOFs: label, state index
  double Ts = 1e-3;              // control period [s]
  double window = 5.0;           // [s] a step's longest record
  double torque_eq = 0;          // [N·m] the torque of the equilibrium (peak_torque_deviation)
  double initial_reference = std::numeric_limits<double>::quiet_NaN();  // [rad] before the first
                                 // period (NaN: the first period's; a change before it is a step)
};

class StepWatch {
 public:
  explicit StepWatch(StepWatchConfig c);

  /// One period: row[0] is t [s]; x the state drawn.
  void on_sample(const double* row, const double* x);
  /// A step is complete and not yet taken.
  bool complete() const { return complete_; }
  /// The complete step's series (allocates: call off the hot path, once per step).
  StepSeries take();
  /// The step being recorded: its start [s], or −1 if none.
  double recording_since() const { return recording_ ? cur_.t_step : -1; }

 private:
  struct Record {
    std::vector<double> t, y, tau, vib;  // vib: n × vibration.size(), sample-major
    std::size_t n = 0;
    double t_step = 0, y0 = 0, y1 = 0;
  };
  void start(double t, double y0, double y1);
  void finish();

  StepWatchConfig c_;
  std::size_t capacity_;
  Record cur_, done_;
  bool recording_ = false, complete_ = false, have_ref_ = false;
  double ref_ = 0, last_change_ = 0;
};

}  // namespace flexlab
