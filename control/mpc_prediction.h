// Condensed MPC prediction: the stacked outputs over the horizon as an affine
// function of the current state, the previous input, a constant input disturbance
// and the input moves (thesis ch. 4, eqs. 4-1…4-3).
//
// Discrete model x_{k+1} = A x_k + B (w_k + d), y_k = C x_k, with m inputs and
// p outputs. Moves Δw_0 … Δw_{Hc−1} (the decision vector ΔW, m·Hc entries);
// w_i = w_{−1} + Σ_{l ≤ min(i, Hc−1)} Δw_l, held after Hc. For j = 1 … Hp,
//     y_j = C A^j x_0 + C Ψ_j (w_{−1} + d) + Σ_{l < min(j, Hc)} C Ψ_{j−l} Δw_l,
// Ψ_j = Σ_{i<j} A^i B (the step response). Stacked (j = 1 … Hp, p rows each):
//     Y = Φ x_0 + Γ (w_{−1} + d) + Θ ΔW,
// and the inputs W = [w_0; …; w_{Hc−1}] = 1⊗w_{−1} + L ΔW, L block lower
// triangular of m×m identities. Units: those of the model; Φ is (p·Hp)×n,
// Γ (p·Hp)×m, Θ (p·Hp)×(m·Hc), L (m·Hc)×(m·Hc).
#pragma once

#include <Eigen/Dense>

namespace flexlab {

struct MpcPrediction {
  Eigen::MatrixXd Phi, Gamma, Theta, L;
  int Hp = 0, Hc = 0;
};

/// Builds the prediction matrices. Requires 1 ≤ Hc ≤ Hp; shapes checked
/// (std::invalid_argument naming the argument). Cost O(Hp·n²·(n + p)).
MpcPrediction mpc_prediction(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                             const Eigen::MatrixXd& C, int Hp, int Hc);

}  // namespace flexlab
