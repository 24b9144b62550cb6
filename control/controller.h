// Controller: the contract between a control law and the Loop.
//
// Once per control period the Loop calls update() with the measurement and the
// reference, and applies the returned actuator command [N·m]. A controller may
// also expose internal signals (state estimates, solve times) for recording.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace flexlab {

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  virtual int num_actuators() const = 0;
  /// Called once before the first update of a run.
  virtual void reset(double t0) = 0;
  /// Returns the actuator command for the next period.
  /// t [s]; y: measurements (rig's labels); reference: controller-defined.
  virtual Eigen::VectorXd update(double t, const Eigen::VectorXd& y,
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
  virtual Eigen::VectorXd state_estimate() const { return {}; }
  /// Extra signals to record each period (e.g. estimated states).
  virtual std::vector<std::string> signal_labels() const { return {}; }
  virtual Eigen::VectorXd signals() const { return {}; }
};

}  // namespace flexlab
