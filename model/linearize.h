// Linear model of an ERLS mechanism about a static equilibrium (thesis eqs.
// 2-24…2-33): Δẋ = F Δx + G Δv, y = H Δx + D Δv.
//
// State Δx = [Δu̇, Δq̇, Δu, Δq] (as the nonlinear state); inputs
// v = [τ (one per joint) [N·m], tip force (global x, y, z) [N]]. F is derived
// analytically: at rest (ẋ_e = 0) F = M_e⁻¹ ∂r/∂x, where ∂r/∂q carries
// ∂K/∂q·u_e and ∂f_g/∂q (eq. 2-31) and ∂Sᵀ/∂q·(f_g − K u_e) (eq. 2-32), and M_e
// includes the u_e-dependent terms of the nonlinear mass matrix, so F is the
// exact Jacobian of the nonlinear right-hand side at the equilibrium.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "model/equilibrium.h"
#include "model/mechanism.h"

namespace flexlab {

struct LinearModel {
  Eigen::MatrixXd F, G, H, D;
  Equilibrium equilibrium;
  Eigen::VectorXd input_e;   // operating-point inputs [τ_e, 0, 0, 0]
  std::vector<std::string> state_labels, input_labels, output_labels;
};

/// Linearizes at joint angles q [rad]. `outputs` are state labels
/// ("q", "u19", "dq" …); empty = full state (H = I).
LinearModel linearize(const Mechanism& m, const Eigen::VectorXd& q,
                      const std::vector<std::string>& outputs = {});

}  // namespace flexlab
