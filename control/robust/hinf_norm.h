// The L∞ (for a stable system: H∞) norm of a StateSpace, over SLICOT AB13DD:
//   ‖G‖∞ = sup_ω σ̄(G(jω))   (continuous),   sup_{θ∈[0,π]} σ̄(G(e^{jθ}))  (discrete, ω = θ/Ts)
// by the Bruinsma–Steinbuch two-step algorithm (Hamiltonian / symplectic pencil
// imaginary-axis / unit-circle eigenvalues, quadratically convergent): an exact peak,
// not a grid sample. A system with a pole on the imaginary axis (unit circle) has an
// infinite norm, reported as such. Stability is not required (the L∞ norm of an
// unstable system is finite without axis poles); callers that mean H∞ check
// is_stable first. Units: [output]/[input]; omega in rad/s.
// Accuracy: norm is σ̄(G) evaluated at omega (a lower bound of the supremum), within
// relative tol of it for a well-defined peak. For a nearly all-pass G (σ̄ flat to ~1e-5
// over wide bands, e.g. the error of an optimal Hankel-norm approximation) the
// Hamiltonian's axis eigenvalues are ill-conditioned and AB13DD may stop short of the
// supremum by more than tol (4.8e-6 relative seen for such a discrete error system).
#pragma once

#include "control/state_space.h"

namespace flexlab {

struct HinfNorm {
  double norm = 0;   // ‖G‖∞ (+inf for a pole on the axis)
  double omega = 0;  // a frequency where the peak is reached [rad/s] (+inf: at ω → ∞,
                     // i.e. σ̄(D); for a pole on the axis, that pole's frequency)
};

/// ‖sys‖∞ to relative accuracy tol (AB13DD's TOL, > 0 and < 1; default 1e-10).
/// Throws std::invalid_argument for a bad system or tol, std::runtime_error when SLICOT
/// fails (the message names AB13DD and its INFO meaning).
HinfNorm hinf_norm(const StateSpace& sys, double tol = 1e-10);

}  // namespace flexlab
