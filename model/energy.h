// Mechanical energy of an ERLS mechanism state [J], evaluated directly from the
// point kinematics by quadrature over every element volume (independently of the
// assembled matrices of the equations of motion, so it can check them):
//   kinetic   ½ ∫ ρ |ṗ|² dV,  ṗ = R [N T (ṙ + u̇) + ([ω̄]× N − N Ω̂) T u]
//   elastic   ½ Σ ūᵀ K̄ ū
//   gravity   −∫ ρ g·p dV
// plus lumped masses (translation and rotation). Rotor inertia ½ J_r q̇².
#pragma once

#include <Eigen/Dense>

#include "model/mechanism.h"

namespace flexlab {

struct MechanicalEnergy {
  double kinetic = 0, elastic = 0, gravity = 0;
  double total() const { return kinetic + elastic + gravity; }
};

MechanicalEnergy mechanical_energy(const Mechanism& m, const Eigen::VectorXd& x);

}  // namespace flexlab
