// Controller: the contract between a control law and the Loop.
//
// Once per control period the Loop calls update() with the measurement and the
// reference, and applies the command it returns [N·m]. A controller may also expose
// internal signals (state estimates, solve times) for recording.
//
// No allocation on the control path: update(), signals() and state_estimate()
// return const references to vectors the controller (or its estimator) owns, sized
// when it is built or on first use, the way Estimator::estimate() does. A reference
// lives as long as the controller; its values are the call's until the controller's
// next update(), reset(), take_over() or signals(): a caller that keeps a value
// copies it. Once a run is going (after its first few periods) update() and
// signals() allocate nothing on the heap (tests/alloc/loop_alloc_test.cpp checks the
// Loop with each controller).
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "control/state_space.h"

namespace flexlab {

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  virtual int num_actuators() const = 0;
  /// Called once before the first update of a run.
  virtual void reset(double t0) = 0;
  /// The actuator command for the next period (num_actuators() entries), in the
  /// controller's own vector.
  /// t [s]; y: measurements (rig's labels); reference: controller-defined.
  virtual const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y,
                                        const Eigen::VectorXd& reference) = 0;
  /// Called instead of reset() when the controller takes over a running loop at t
  /// from another one: u_prev is the command of the period before [N·m], x_hat_prev
  /// the previous controller's state_estimate() (may be empty). A controller with
  /// memory (an estimator, a previous input) seeds it from these so that its first
  /// commands continue the loop's motion. Default: reset(t).
  virtual void take_over(double t, const Eigen::VectorXd& u_prev, const Eigen::VectorXd& x_hat_prev) {
    (void)u_prev;
    (void)x_hat_prev;
    reset(t);
  }
  /// The controller's estimate of the plant state for the next period (its
  /// estimator's, possibly augmented with disturbances), empty if it has none.
  virtual const Eigen::VectorXd& state_estimate() const { return empty(); }
  /// Extra signals to record each period (e.g. estimated states).
  virtual std::vector<std::string> signal_labels() const { return {}; }
  /// Their values now, in signal_labels() order (a member this call refreshes).
  virtual const Eigen::VectorXd& signals() const { return empty(); }
  /// The law about its operating point as a discrete LTI system from the Loop's
  /// measurement y (num_measurements entries) to the command u, at the period Ts [s]:
  ///   x_c⁺ = A x_c + B y,  u = C x_c + D y   (deviations; the reference held; limits and
  ///   anti-windup inactive), for the loop analysis (control/loop_analysis.h). Empty when
  ///   the law is not linear there (MPC's constraints) or not provided (the default).
  virtual std::optional<StateSpace> linear_law(double Ts, int num_measurements) const {
    (void)Ts;
    (void)num_measurements;
    return std::nullopt;
  }

 protected:
  /// An empty vector to return a reference to.
  static const Eigen::VectorXd& empty() {
    static const Eigen::VectorXd e;
    return e;
  }
};

}  // namespace flexlab
