// Rig: "sensors in, actuators out". The Loop talks to every rig — a simulated
// one (SimRig) or a real one over the network (NetworkRig, docs/rig-protocol.md) — only through this.
//
// Units: time [s], actuator commands [N·m], measurements in the units of their
// labels (angles [rad], displacements [m]).
// The per-period calls (read, write, applied_torque, true_state) return const
// references to the rig's own members and allocate nothing once the run is going:
// a reference stays valid until the next call that changes it (read() until the
// next read(), applied_torque() until the next write(), true_state() until the
// next advance_to()); a caller that keeps a value copies it.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "model/plant.h"

namespace flexlab {

/// One sensor sample: the values read and the rig time they were taken at.
struct Measurement {
  double t = 0.0;
  Eigen::VectorXd y;
};

class Rig {
 public:
  virtual ~Rig() = default;
  virtual std::vector<std::string> measurement_labels() const = 0;
  virtual int num_actuators() const = 0;
  /// Current rig time [s].
  virtual double time() const = 0;
  /// Reads the sensors now (a reference to the rig's own sample, valid until the next read()).
  virtual const Measurement& read() = 0;
  /// Sends actuator commands and external loads (simulation only; a real rig
  /// ignores loads), held until the next write().
  virtual void write(const Eigen::VectorXd& actuator_torque,
                     const std::vector<NodalLoad>& loads) = 0;
  /// The actuator torque [N·m] in effect since the last write(), after the
  /// rig's own limits (saturation). Empty when the rig cannot tell; the Loop
  /// then records what it wrote.
  virtual const Eigen::VectorXd& applied_torque() const { return empty(); }
  /// Lets the rig run until time t: a simulated rig integrates, a real rig waits.
  virtual void advance_to(double t) = 0;
  /// The true plant state when the rig knows it (simulation); empty otherwise.
  virtual const Eigen::VectorXd& true_state() const { return empty(); }
  virtual std::vector<std::string> true_state_labels() const { return {}; }

 protected:
  /// An empty vector to return a reference to.
  static const Eigen::VectorXd& empty() {
    static const Eigen::VectorXd e;
    return e;
  }
};

}  // namespace flexlab
