// A direct SUNDIALS (v6) linear solver for CVODE's Newton systems when the ODE
// is second order: x = [v; p] (m entries each) with p' = v. Then the Jacobian is
// J = [[A_v, A_p], [I, 0]] and the Newton matrix I − γJ = [[P, Q], [−γI, I]]
// with P = I − γA_v, Q = −γA_p, so its systems reduce to one of size m:
//   (P + γQ) dv = b_v − Q b_p,   dp = b_p + γ dv,
// whose LU costs an eighth of the 2m × 2m one. The solver reads P, Q and γ off
// CVODE's dense matrix (γ = −(I − γJ)(m, 0)), so the Jacobian it is given must
// have the lower rows [I 0] exactly; CvodeIntegrator with OdeOptions::second_order
// guarantees that. Dimensionless: it solves whatever units the state has.
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

namespace flexlab {

/// A new solver for states of size 2m, to pass to CVodeSetLinearSolver with a
/// 2m × 2m dense SUNMatrix; free it with SUNLinSolFree. nullptr if out of memory.
SUNLinearSolver second_order_linear_solver(int m, SUNContext ctx);

}  // namespace flexlab
