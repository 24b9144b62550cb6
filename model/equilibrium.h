// Static equilibrium of an ERLS mechanism at fixed joint angles q [rad]:
// the elastic deflection u_e [m, rad] under gravity (and optional static nodal
// loads), K(q) u_e = f_g(q) + f, and the joint torques τ_e [N·m] that hold it.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "model/mechanism.h"
#include "model/plant.h"

namespace flexlab {

struct Equilibrium {
  Eigen::VectorXd q;       // joint angles [rad]
  Eigen::VectorXd u;       // elastic deflection (free DOFs)
  Eigen::VectorXd torque;  // holding torques [N·m]
  Eigen::VectorXd x;       // full state [0, 0, u, q]
};

/// Assembled elastic stiffness K(q) on the free DOFs (global frame) [N/m, N·m/rad].
Eigen::MatrixXd assemble_stiffness(const Mechanism& m, const Eigen::VectorXd& q);

/// Throws std::invalid_argument if q has the wrong size or is not finite, and
/// std::runtime_error if the structure is not supported (singular K).
Equilibrium static_equilibrium(const Mechanism& m, const Eigen::VectorXd& q,
                               const std::vector<NodalLoad>& loads = {});

}  // namespace flexlab
