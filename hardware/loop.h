// Loop: runs a Controller against a Rig through a Scenario, records every period,
// and is paced by a Clock. The batch run (BatchClock), the live run (RealTimeClock,
// the server calling step()) and a hardware run (a network Rig) are this one Loop.
//
// Period k (k = 0 … N−1, N = sample_count(scenario)), τ_k = k·Ts, t_k = t0 + τ_k
// (computed, never accumulated; t0 = the rig's time at the first step):
//   y        = rig.read()  (+ the scenario's measurement pulses active at τ_k: sensor
//              error the controller, the estimator and the meas.* columns see)
//   r        = reference_at(scenario, τ_k)
//   u        = controller.update(t_k, y, r)            (checked: size, finite)
//   d        = disturbance_torque_at(scenario, τ_k)
//   rig.write(u + d, loads_at(scenario, τ_k));  u_applied = rig.applied_torque()
//             (after the rig's saturation; u + d if the rig cannot tell)
//   x̂_k = estimator.estimate();  estimator.update(t_k, y, u_applied)   (if any)
//   record t_k, true state, y, r, u, d, u_applied, controller signals, x̂_k
//             (the estimator is predictive, so x̂_k — taken before update — is
//             its estimate of the state at t_k, aligned with true.* in the row)
//   rig.advance_to(t_{k+1});  clock.wait_until(t_{k+1})
// Switching controllers (live retuning): replace_controller() may be called from
// any thread while the Loop runs; the new controller (already designed — the
// expensive part stays off the control path) takes over at the start of the next
// period: it takes over at t_k (Controller::take_over with the previous command and
// the old controller's state estimate, so estimators and input memories continue;
// if it throws, the old controller keeps running and last_switch_error() says why)
// and its commands are blended in by BumplessTransfer (control/bumpless.h), so the
// command at the switch equals the previous one. Its
// signals are recorded under the run's original ctrl.* columns by label (NaN where
// it has no such signal; LoopSetup::extra_signals reserves columns for signals the
// first controller does not have). A controller with the wrong actuator count is refused at
// once (std::invalid_argument) and the old one keeps running.
// Live runs (the server): `unbounded` runs until the caller stops stepping (the
// scenario's schedule ends at its duration and its last reference then holds);
// `live` adds what a person changes meanwhile (hardware/live_inputs.h: reference
// override, force pulses, spring pull — recorded as live.*); `sink` sees each
// period's row as it is made (with the true state, or on a rig that cannot know it
// the controller's state estimate); `keep_samples = false` keeps the Recorder's columns
// but no rows (a live session keeps its own bounded window).
// Any exception inside a period (DivergenceError from the plant, a rejected
// input, a non-finite command) ends the run: the samples recorded so far are
// kept (sample k is kept if it failed only while advancing to t_{k+1}) and
// LoopResult says what happened. Units: time [s], torques [N·m].
// Allocation: once the run is going (after its first few periods) step() allocates
// nothing of its own — the period's vectors are members, the scenario is evaluated
// into them, and the rig, the controller and the estimator hand back references to
// theirs (the contracts in rig.h, controller.h, estimator.h). What still may: the
// plant under a SimRig (set_input, advance_to), a live spring pull's node_motion,
// a Recorder run past the rows it reserved, a SampleSink, a controller switch, an
// error. tests/alloc/loop_alloc_test.cpp counts it.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "control/bumpless.h"
#include "control/controller.h"
#include "hardware/clock.h"
#include "hardware/recorder.h"
#include "hardware/rig.h"
#include "hardware/live_inputs.h"
#include "hardware/sample_sink.h"
#include "hardware/scenario.h"

namespace flexlab {

class Estimator;

/// Everything a Loop runs. rig and controller are required.
struct LoopSetup {
  std::shared_ptr<Rig> rig{};
  std::shared_ptr<Controller> controller{};
  Scenario scenario{};
  std::shared_ptr<Estimator> estimator{};  // optional: recorded as est.<label>
  Eigen::VectorXd x0_hat{};              // estimator's x̂(t0); empty = zeros of labels().size()
  std::shared_ptr<Clock> clock{};        // empty = BatchClock (as fast as possible)
  double bumpless_time_constant = 0.05;  // [s] blend of a switched-in controller (0 = none)
  bool unbounded = false;                // run until stopped (total_samples() = LONG_MAX)
  bool keep_samples = true;              // false: the Recorder stores no rows
  std::shared_ptr<SampleSink> sink{};    // optional: sees every row
  std::shared_ptr<LiveInputs> live{};    // optional: live reference and loads
  // ctrl.* columns reserved beyond the first controller's own signals (those it lacks,
  // in order): NaN until a controller switched in reports them (a live session's MPC
  // solve time after a switch from LQR).
  std::vector<std::string> extra_signals{};
};

struct LoopResult {
  bool ok = true;      // false if the run stopped on an error
  std::string error{};  // what stopped it ("rig.advance_to(0.31): ..."), empty if ok
  double t_end = 0.0;  // the rig's time when the run stopped or finished [s]
  long samples = 0;    // periods recorded
  long overruns = 0;   // the clock's missed deadlines
};

class Loop {
 public:
  /// Checks the parts fit: throws std::invalid_argument naming what does not
  /// (missing rig/controller, controller vs rig actuator counts, the scenario's
  /// fields, torque pulse sizes, x0_hat size).
  explicit Loop(LoopSetup setup);

  /// Runs one control period (starting the run on the first call). Returns true
  /// if the period completed; false once the run has finished or failed.
  bool step();
  /// Runs every remaining period, paced only by the clock (BatchClock: as fast
  /// as possible), and returns the result. `stop` (if given) is asked every 256
  /// periods; when it answers a reason, the run ends there with that error.
  LoopResult run_batch(const std::function<std::string()>& stop = {});

  bool finished() const { return failed_ || k_ >= n_; }
  const LoopResult& result() const { return result_; }
  /// Periods in the whole run (N; LONG_MAX when unbounded).
  long total_samples() const { return n_; }
  /// Periods done so far (k).
  long samples_done() const { return k_; }
  /// Start time of the next period, t0 + k·Ts [s].
  double next_time() const;

  const Recorder& recorder() const { return recorder_; }
  const Scenario& scenario() const { return scenario_; }
  Rig& rig() { return *rig_; }
  /// The running controller. For the stepping thread only: another thread holding
  /// this reference across a switch would see it destroyed.
  Controller& controller() { return *controller_; }
  /// Hands the Loop a new controller for the next period (thread-safe; see above).
  void replace_controller(std::shared_ptr<Controller> next);
  /// Controller switches done so far (stepping thread).
  long controller_switches() const { return switches_; }
  /// Why the last handed-over controller was not taken, empty if it was.
  const std::string& last_switch_error() const { return last_switch_error_; }
  Clock& clock() { return *clock_; }
  /// The live inputs (null if the Loop has none).
  const std::shared_ptr<LiveInputs>& live() const { return live_; }

 private:
  void start();
  void take_pending_controller(double t);
  RecorderLayout make_layout() const;

  std::shared_ptr<Rig> rig_;
  std::shared_ptr<Controller> controller_;
  std::shared_ptr<Estimator> estimator_;
  std::shared_ptr<Clock> clock_;
  std::shared_ptr<SampleSink> sink_;
  std::shared_ptr<LiveInputs> live_;
  bool keep_samples_ = true;
  bool unbounded_ = false;
  // The period's values (members, so a period allocates nothing once they are sized).
  std::vector<double> row_;               // the period's packed row
  std::vector<NodalLoad> loads_;
  Eigen::VectorXd live_record_;
  Eigen::VectorXd no_state_;              // empty: the true state of a rig that has none
  std::vector<int> measurement_pulse_index_;  // per scenario measurement pulse: its index in y
  Eigen::VectorXd y_pulsed_;              // y plus the active measurement pulses
  Eigen::VectorXd r_scenario_, r_live_;   // the scenario's reference, the live one
  Eigen::VectorXd u_, d_, u_cmd_;         // the command (blended), the disturbance, their sum
  Eigen::VectorXd x_hat_;                 // the estimator's x̂(t_k), taken before its update
  Eigen::VectorXd x_hat_prev_;            // the old controller's estimate at a switch
  Scenario scenario_;
  Eigen::VectorXd x0_hat_;
  Recorder recorder_;
  std::mutex pending_mutex_;
  std::shared_ptr<Controller> pending_;
  BumplessTransfer bumpless_;
  bool blend_next_ = false;
  long switches_ = 0;
  std::string last_switch_error_;
  Eigen::VectorXd last_command_;
  std::vector<std::string> extra_signals_;  // LoopSetup::extra_signals
  std::vector<int> signal_map_;  // controller signal i → recorded ctrl column (−1: none)
  Eigen::VectorXd signals_;      // recorded ctrl.* values, in the run's layout
  int num_actuators_ = 0;
  bool has_true_state_ = false;
  bool started_ = false;
  bool failed_ = false;
  double t0_ = 0.0;
  long k_ = 0;
  long n_ = 0;
  LoopResult result_;
};

}  // namespace flexlab
