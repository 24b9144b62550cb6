// Glover–McFarlane H∞ loop-shaping design (thesis § 5.4.1, eq. 5-20, Fig. 5.11), over
// SLICOT SB10ID.
//
// The plant G (continuous, p outputs, m inputs) is shaped by a pre-compensator W1 (m×m)
// and a post-compensator W2 (p×p): G_s = W2 G W1. SB10ID robustly stabilizes G_s against
// normalized coprime-factor uncertainty; its controller is for POSITIVE feedback
// (u = K y). Here it is returned for negative feedback, K_s = −K_SB10ID (u = −K_s y),
// and the controller that runs on G is K = W1 K_s W2 (negative feedback, p inputs → m
// outputs). The achieved γ is computed afterwards, independently of SB10ID, as the H∞
// norm of the four-block closed loop
//   γ = ‖ [I; K_s] (I + G_s K_s)⁻¹ [I  G_s] ‖∞,
// and the normalized coprime stability margin is ε = 1/γ (ε ≥ 0.25 is a usual target).
// factor ≥ 1: 1 asks for the optimal controller, > 1 for a suboptimal one with
// γ = factor·γ_min (better conditioned; SB10ID's FACTOR). Units: those of G, W1, W2.
#pragma once

#include "control/state_space.h"

namespace flexlab {

struct LoopShaping {
  StateSpace shaped_plant;       // G_s = W2 G W1
  StateSpace shaped_controller;  // K_s for G_s, negative feedback
  StateSpace controller;         // K = W1 K_s W2 for G, negative feedback
  double gamma = 0;              // ‖[I; K_s](I + G_s K_s)⁻¹[I  G_s]‖∞ (hinf_norm)
  double margin = 0;             // ε = 1/γ
};

/// Loop-shaping design for G with weights W1 (m×m) and W2 (p×p) (static_gain for a
/// constant weight). Throws std::invalid_argument for bad systems, a discrete one,
/// mismatched weights, a shaped plant without states or factor < 1 (naming it);
/// std::runtime_error when SLICOT fails (the message names SB10ID and its INFO meaning),
/// the closed loop is not stable, or γ exceeds factor·γ_min (γ_min = √(1 + ρ(XZ)) from
/// the normalized coprime factor Riccati equations, solved again by solve_care): at
/// factor = 1 SB10ID's order reduction of the optimal (descriptor) controller can fail
/// numerically — always for a one-state shaped plant, whose optimal controller is
/// static — and return K_s ≈ 0; a factor slightly above 1 (1 + 1e-6) avoids it.
LoopShaping loop_shaping(const StateSpace& G, const StateSpace& W1, const StateSpace& W2,
                         double factor = 1.1);

}  // namespace flexlab
