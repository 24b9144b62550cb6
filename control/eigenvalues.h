// Eigenvalues of a real square matrix, balanced first (LAPACK dgeev).
//
// dgeev permutes and scales A by powers of two (dgebal) before the QR algorithm,
// which keeps the eigenvalues of badly scaled stiff models (entries 1…1e10, physical
// coordinates) accurate to ~ε·‖balanced A‖ instead of ε·‖A‖. Units: those of A
// (rad/s for a continuous state matrix). Throws std::runtime_error if QR fails and
// std::invalid_argument for a non-square or non-finite A.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& A);

}  // namespace flexlab
