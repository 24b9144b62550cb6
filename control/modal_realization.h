// Modal realisation: (A, B, C) in real block-diagonal modal coordinates, keeping only
// the modes the input reaches AND the output sees — the minimal realisation of a system
// with distinct eigenvalues (a mode is then controllable and observable or it is not:
// the PBH test per eigenvalue).
//
//   x = T z,   z = T⁺ x (T⁺ = the kept rows of the modal basis' inverse),
//   ż = A_r z + B_r u,   y = C_r z + D u,
//   A_r = blockdiag(…, [σ ω; −ω σ], …, λ_real, …)   for λ = σ ± jω,
// ordered by |λ|. Each mode's coordinates are scaled so that its rows of B_r have unit
// norm (z then reads "mode excitation per unit input": independent process noise of
// intensity ε on every z is the same relative disturbance for every mode).
// A mode is kept when ‖w_i B‖ / (‖w_i‖ ‖B‖) and ‖C v_i‖ / (‖C‖ ‖v_i‖) both exceed tol
// (v_i, w_i its right and left eigenvectors). Computed after exact power-of-two
// balancing of A (balance.h), as stiff mechanism models need. Units: those of the model.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "control/state_space.h"

namespace flexlab {

struct ModalRealization {
  StateSpace sys;                           // (A_r, B_r, C_r, D), continuous
  Eigen::MatrixXd T;                        // n × r: x = T z
  Eigen::MatrixXd T_inv;                    // r × n: z = T_inv x (exact on the kept modes)
  std::vector<std::complex<double>> poles;  // one per kept mode (Im ≥ 0) [rad/s]
  int dropped = 0;                          // modes the input or the output does not reach
};

/// Throws std::invalid_argument (message starting "modal_realization:") for a discrete or
/// invalid sys, tol outside (0, 1), or an A whose eigenvectors are (nearly) dependent
/// (a defective A, e.g. a free rigid-body coordinate: a double pole at 0).
ModalRealization modal_realization(const StateSpace& sys, double tol = 1e-8);

}  // namespace flexlab
