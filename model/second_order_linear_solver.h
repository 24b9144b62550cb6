// Half-size Newton systems for CVODE when the ODE is second order: x = [v; p]
// (m entries each) with p' = v. The Jacobian is J = [[A_v, A_p], [I, 0]], so
// the Newton matrix I − γJ = [[I − γA_v, −γA_p], [−γI, I]] and its systems
// reduce to one of size m:
//   R dv = b_v − Q b_p,   dp = b_p + γ dv,   R = I − γA_v − γ²A_p,  Q = −γA_p,
// whose LU costs an eighth of the 2m × 2m one. CvodeIntegrator installs both
// halves: second_order_newton_matrix() as CVODE's linear-system function writes
// R, Q and γ into the dense 2m × 2m SUNMatrix (not I − γJ itself), and the
// SUNDIALS (v6) linear solver below factors and solves from that layout.
// Dimensionless: it solves whatever units the state has.
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include <Eigen/Dense>

namespace flexlab {

/// Writes, into the 2m × 2m dense matrix A, R (top left), Q (top right) and
/// −γ at (m, 0), from Jtop = [A_v, A_p] (m × 2m, the v' rows of J).
void second_order_newton_matrix(const Eigen::Ref<const Eigen::MatrixXd>& Jtop, double gamma, SUNMatrix A);

/// A new solver for states of size 2m that reads A as written above; pass it to
/// CVodeSetLinearSolver with that matrix, free it with SUNLinSolFree.
/// nullptr if out of memory.
SUNLinearSolver second_order_linear_solver(int m, SUNContext ctx);

}  // namespace flexlab
