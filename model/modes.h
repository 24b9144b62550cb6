// Modal analysis of a linear mechanism model: eigenvalues λ of F, natural
// frequency |λ| [rad/s], damping ratio −Re λ / |λ|, and mode shapes (the
// displacement part [u; q] of the eigenvector, phase-aligned to be real and
// scaled to a largest entry of 1). One mode per complex-conjugate pair; real
// poles (rigid or gravity-unstable modes) are modes of their own.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "model/linearize.h"

namespace flexlab {

struct Mode {
  std::complex<double> eigenvalue;
  double frequency = 0;   // |λ| [rad/s]
  double damping = 0;     // ζ = −Re λ / |λ| (1 for a stable real pole, −1 unstable)
  bool oscillatory = false;
  bool rigid = false;     // |λ| ≈ 0: a free rigid coordinate (split Jordan pair)
  Eigen::VectorXd shape;  // [u (free DOFs); q], real, max |entry| = 1
};

/// Modes sorted by frequency.
std::vector<Mode> modal_analysis(const LinearModel& lm);

}  // namespace flexlab
