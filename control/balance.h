// Diagonal balancing of a square matrix (LAPACK dgebal, job 'S': scaling only).
//
// Returns d (powers of two, so the similarity is exact in floating point) such that
// D⁻¹ M D with D = diag(d) has rows and columns of comparable 1-norms. Stiff models in
// physical coordinates (entries 1…1e10) become entries ~√(1e10) = 1e5 after balancing,
// which keeps eigenvalues, matrix exponentials and Riccati solves accurate. Unitless.
// Returns all ones if M is empty or dgebal fails.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

Eigen::VectorXd balancing_scaling(const Eigen::MatrixXd& M);

}  // namespace flexlab
