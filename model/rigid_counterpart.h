// The rigid counterpart of a one-joint flexible mechanism about its motor axis
// (thesis eq. 6-3): what a rigid-model force estimator needs at joint angle q.
//   J        the mechanism's inertia about the joint axis at u = 0, the q–q entry of
//            the ERLS mass matrix M(q, u = 0) [kg·m²] (rotor inertia included);
//   tau_g    the gravity torque about the axis at the rigid pose, the q entry of the
//            ERLS right-hand side at x = [0, 0, 0, q] with no input [N·m];
//   arm      the distance of node `node` from the axis at that pose [m], the moment
//            arm of a tangential force there: a force F at the node makes the torque
//            arm·F_t about the axis.
// Units: SI. One joint only (std::invalid_argument otherwise).
#pragma once

#include "model/mechanism.h"

namespace flexlab {

struct RigidCounterpart {
  double J = 0;      // [kg·m²]
  double tau_g = 0;  // [N·m]
  double arm = 0;    // [m]
};

/// At joint angle q [rad] for node `node` (0-based; default the tip).
RigidCounterpart rigid_counterpart(const Mechanism& m, double q, int node = -1);

}  // namespace flexlab
