// OpenLoopController: applies a constant actuator torque [N·m], ignoring the
// measurement and the reference — e.g. zero, or the equilibrium torque τ_e that
// holds a mechanism still, so an experiment's excitation comes only from the
// scenario's torque pulses.
#pragma once

#include "control/controller.h"

namespace flexlab {

class OpenLoopController : public Controller {
 public:
  /// Zero torque on num_actuators (>= 1) actuators.
  explicit OpenLoopController(int num_actuators);
  /// A constant torque (non-empty, finite).
  explicit OpenLoopController(Eigen::VectorXd torque);

  std::string name() const override { return "open_loop"; }
  int num_actuators() const override { return static_cast<int>(torque_.size()); }
  void reset(double) override {}
  /// The torque (no allocation).
  const Eigen::VectorXd& update(double t, const Eigen::VectorXd& y,
                                const Eigen::VectorXd& reference) override;

  const Eigen::VectorXd& torque() const { return torque_; }
  /// Changes the torque (same size, finite); takes effect at the next update.
  void set_torque(const Eigen::VectorXd& torque);

 private:
  Eigen::VectorXd torque_;
};

}  // namespace flexlab
