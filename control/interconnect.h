// Interconnections of StateSpace systems (control/state_space.h): series, parallel,
// feedback, append. The combined state is [x₁; x₂] (sys1's / plant's state first).
//
//   series(G1, G2)      y = G2(G1(u)):  A = [A1 0; B2C1 A2], B = [B1; B2D1],
//                       C = [D2C1 C2], D = D2D1            (G(s) = G2(s)·G1(s))
//   parallel(G1, G2)    y = G1 u + G2 u: A = diag(A1, A2), B = [B1; B2],
//                       C = [C1 C2], D = D1 + D2
//   feedback(P, K, σ)   u = r + σ·K(y), y = P(u), from r to y; with
//                       E = (I − σ D1 D2)⁻¹ (p×p):
//                         y = E (C1 x1 + σ D1 C2 x2 + D1 r)
//                         u = r + σ (C2 x2 + D2 y)
//                       σ = −1 (default) is negative feedback: P/(1 + PK) for SISO.
//                       I − σ D1 D2 singular (reciprocal condition < p·ε) is an
//                       algebraic loop without a solution: ill-posed, an error.
//   append(G1, G2)      [y1; y2] = diag(G1, G2) [u1; u2]   (block diagonal)
//   lower_lft(P, K, nm, nc)   F_l(P, K): P's last nc inputs u are driven by K, whose
//                       inputs are P's last nm outputs y (u = K y, no sign change):
//                       from P's other inputs w to its other outputs z,
//                       F_l = P11 + P12 K (I − P22 K)⁻¹ P21; state [x_P; x_K].
//                       I − D22 D_K singular is ill-posed, an error.
// Both systems must have the same Ts (continuous with continuous, or equal sample
// periods to 1e-12 relative); the result has that Ts. Dimension mismatches, Ts
// mismatches, σ ∉ {−1, +1} and ill-posed loops throw std::invalid_argument naming the
// argument. Static gains (no states, control/state_space.h static_gain) are fine.
// Units: those of the systems; the caller keeps them consistent.
#pragma once

#include "control/state_space.h"

namespace flexlab {

/// The output of sys1 drives sys2 (outputs of sys1 = inputs of sys2).
StateSpace series(const StateSpace& sys1, const StateSpace& sys2);

/// Same input, outputs summed (equal input and output counts).
StateSpace parallel(const StateSpace& sys1, const StateSpace& sys2);

/// Closed loop from r to y of plant (m inputs, p outputs) with controller (p inputs,
/// m outputs) in the feedback path, u = r + sign·controller(y); sign is −1 or +1.
StateSpace feedback(const StateSpace& plant, const StateSpace& controller, int sign = -1);

/// Block-diagonal stacking: inputs [u1; u2], outputs [y1; y2].
StateSpace append(const StateSpace& sys1, const StateSpace& sys2);

/// Lower linear fractional transformation (see above): K has nm inputs, nc outputs.
StateSpace lower_lft(const StateSpace& P, const StateSpace& K, int measurements, int controls);

}  // namespace flexlab
