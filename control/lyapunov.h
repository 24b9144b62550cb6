// Lyapunov and Stein (discrete Lyapunov) equations, SLICOT SB03MD (Bartels–Stewart).
//
//   continuous  AᵀX + XA = C,        discrete (Stein)  AᵀXA − X = C,
// C symmetric n×n, X symmetric n×n. Unique iff λᵢ + λⱼ ≠ 0 (continuous) or λᵢλⱼ ≠ 1
// (discrete) for all eigenvalues of A; e.g. for a stable A and C = −Q the solution is
// the observability Gramian-like X = ∫ e^{Aᵀt} Q e^{At} dt ≥ 0. Units: [X] = [C]·s
// (continuous) or [C] (discrete). Inputs are validated (std::invalid_argument naming the
// argument); a singular or nearly singular equation throws std::runtime_error.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

/// X with AᵀX + XA = C.
Eigen::MatrixXd solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

/// X with AᵀXA − X = C.
Eigen::MatrixXd solve_stein(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

namespace detail {
/// Unchecked core shared with the Riccati Newton steps: solves in place (C ← X),
/// returns false if SB03MD failed or the equation was (nearly) singular.
bool sb03md_solve(bool discrete, const Eigen::MatrixXd& A, Eigen::MatrixXd& C);
}  // namespace detail

}  // namespace flexlab
