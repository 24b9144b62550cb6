// Steady-state target: the state and input at which a linear model rests with its
// controlled outputs at a reference (deviation coordinates about the model's
// operating point).
//
// Continuous  0 = A x_s + B u_s,      Discrete  x_s = A x_s + B u_s,
//             r = Cr x_s                         r = Cr x_s,
// with as many inputs as references (m = nr), so the system
//     [A (or A − I)  B; Cr  0] [x_s; u_s] = [0; r]
// is square; its solution is linear in r: x_s = Nx r, u_s = Nu r. Units: x_s in
// the state's units per unit reference, u_s in the input's.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

struct SteadyStateTarget {
  Eigen::MatrixXd Nx;  // n×nr
  Eigen::MatrixXd Nu;  // m×nr
};

/// Throws std::invalid_argument naming the argument for bad shapes or m ≠ nr, and
/// std::runtime_error if the target system is singular (e.g. an output that the
/// inputs cannot hold still, or a reference on a free integrator's velocity).
SteadyStateTarget steady_state_target(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                      const Eigen::MatrixXd& Cr, bool discrete);

}  // namespace flexlab
