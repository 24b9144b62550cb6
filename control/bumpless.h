// BumplessTransfer: blends a newly switched-in controller's command into the loop
// so the actuator command does not jump at the switch.
//
// At the switch time t_s the offset o = u_prev − u_new(t_s) is taken (u_prev: the
// command of the period before); afterwards
//     u(t) = u_new(t) + o · e^{−(t − t_s)/T},
// so u(t_s) = u_prev exactly and the new controller takes full authority with time
// constant T [s] (T = 0: an immediate switch). The new controller is unaware of the
// offset; its own state (integrators, estimators) sees its own command, which the
// blend makes differ from the applied one only by the decaying o.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

struct BumplessTransfer {
  double T = 0.05;          // blend time constant [s], ≥ 0
  bool active = false;
  double t_switch = 0.0;
  Eigen::VectorXd offset;

  /// Called with the new controller's first command in u; leaves the blended
  /// command (u_prev) in u.
  void start(double t, const Eigen::VectorXd& u_prev, Eigen::VectorXd& u);
  /// Blends the command u in place at t (u unchanged once e^{−(t − t_s)/T} < 1e-12).
  /// Neither allocates once the offset is sized.
  void apply(double t, Eigen::VectorXd& u);
};

}  // namespace flexlab
