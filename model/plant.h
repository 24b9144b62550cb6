// Plant: the contract between a simulated mechanism and the rig that wraps it.
//
// A plant integrates its own continuous dynamics between calls. Inputs are held
// constant (zero-order hold) from one set_input() to the next: actuator torques
// [N·m] for each actuated joint, plus external nodal loads (force [N] and moment
// [N·m] in the global frame) at mechanism nodes (1-based node numbers).
// State layout and labels are the plant's own (for the ERLS mechanism:
// x = [u̇ (elastic rates), q̇, u (elastic DOFs), q], SI units).
#pragma once

#include <Eigen/Dense>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexlab {

/// An external load on one node: global-frame force [N] and moment [N·m].
struct NodalLoad {
  int node = 0;  // 1-based node number, as in the mechanism's DOF labels
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
};

/// Thrown when an integration diverges (NaN, blow-up, solver failure); the
/// message says what happened and at which time.
struct DivergenceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Plant {
 public:
  virtual ~Plant() = default;
  virtual int num_states() const = 0;
  virtual int num_actuators() const = 0;
  virtual std::vector<std::string> state_labels() const = 0;
  /// Sets the time and state; clears loads and actuator inputs to zero.
  virtual void reset(double t0, const Eigen::VectorXd& x0) = 0;
  /// Holds these inputs until the next call. Throws std::invalid_argument
  /// (naming the field) on a wrong size, a non-finite value or a missing node.
  virtual void set_input(const Eigen::VectorXd& actuator_torque,
                         const std::vector<NodalLoad>& loads) = 0;
  /// Integrates to time t (>= time()). Throws DivergenceError on divergence.
  virtual void advance_to(double t) = 0;
  virtual double time() const = 0;
  virtual const Eigen::VectorXd& state() const = 0;
};

}  // namespace flexlab
