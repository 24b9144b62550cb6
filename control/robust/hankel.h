// Hankel singular values and optimal Hankel-norm model reduction (thesis § 5.3,
// eqs. 5-1 … 5-14), over SLICOT AB13AD and AB09ED.
//
// For a system G = (A, B, C, D) (continuous or discrete, StateSpace.Ts), G splits
// additively into G = G_s + G_u: G_s holds the poles with Re λ < alpha (continuous) or
// |λ| < alpha (discrete), G_u the rest (the rigid or unstable part). With P, Q the
// controllability and observability Gramians of G_s (AP + PAᵀ + BBᵀ = 0,
// AᵀQ + QA + CᵀC = 0; discrete APAᵀ − P + BBᵀ = 0, AᵀQA − Q + CᵀC = 0), the Hankel
// singular values are σ_i = √λ_i(PQ), decreasing.
// They measure how much each state of a balanced realization carries from past inputs
// to future outputs, and bound any reduction of G_s to order k:
//   σ_{k+1} ≤ ‖G_s − G_r‖∞ (any G_r of order k),
//   ‖G_s − G_r‖∞ ≤ 2 Σ_{i>k} σ_i (optimal Hankel-norm G_r with its D chosen as AB09ED
//   does; Glover 1984, Thm 9.7 of the thesis's [83]). The sharper one-sum bound
//   Σ_{i>k} σ_i needs Glover's optimal constant D₀, which AB09ED's D_r is not: on a
//   lightly damped structure ‖G_s − G_r‖∞ reached 1.43 Σ_{i>k} σ_i
//   (tests/control/robust/test_hankel.cpp).
// hankel_norm_reduction keeps G_u whole and replaces G_s by its optimal Hankel-norm
// approximation of order `order − (states of G_u)`, so the reduced model has `order`
// states. Units: those of the system (σ in [output]/[input]).
#pragma once

#include <Eigen/Dense>

#include "control/state_space.h"

namespace flexlab {

/// The stable part's Hankel singular values and the size of the part kept aside.
struct HankelSingularValues {
  Eigen::VectorXd sigma;  // σ_1 ≥ σ_2 ≥ … ≥ 0 of G_s, one per state of G_s
  int unstable = 0;       // states of G_u (poles with Re λ ≥ alpha, resp. |λ| ≥ alpha)
};

/// Hankel singular values of the alpha-stable part of sys (AB13AD, after the additive
/// stable/unstable split). alpha: the stability boundary, ≤ 0 for a continuous system
/// (default 0; a slightly negative value puts lightly damped or zero poles in G_u),
/// in [0, 1] for a discrete one (default 1 is used when alpha ≤ 0 there).
/// Throws std::invalid_argument for a bad system or alpha, std::runtime_error when
/// SLICOT fails (the message names AB13AD and its INFO meaning).
HankelSingularValues hankel_singular_values(const StateSpace& sys, double alpha = 0);

/// Result of a Hankel-norm reduction.
struct HankelReduction {
  StateSpace reduced;   // order states: G_u's first, then G_r's (AB09ED's order)
  Eigen::VectorXd sigma;  // the stable part's Hankel singular values (all of them)
  int unstable = 0;       // states of G_u, kept
  /// Bounds on ‖G_s − G_r‖∞ = ‖G − reduced‖∞ from sigma: σ_{k+1} and 2 Σ_{i>k} σ_i,
  /// k = order − unstable (0 when k ≥ the stable part's size).
  double lower_bound = 0, upper_bound = 0;
};

/// Optimal Hankel-norm approximation of sys to `order` states (AB09ED, which has no JOB
/// argument: it always uses the square-root balancing formulas; EQUIL = 'S' scaling,
/// ORDSEL = 'F' fixed order, default minimal-realization tolerance; a discrete system is
/// reduced through AB09ED's internal bilinear map), keeping the alpha-unstable part.
/// order must be ≥ unstable states and ≤ num_states(sys). AB09ED may return fewer
/// states than asked, and the reduced model then has them: when σ_k = σ_{k+1} (to
/// √(n·ε) relative) it cuts below the multiple σ, and it never exceeds the order of a
/// minimal realization (σ_i ≤ n·ε·σ_1 count as zero). The bounds use the returned order.
/// Throws std::invalid_argument for a bad system, alpha or order (naming "order", and
/// the unstable count when it is below it), std::runtime_error when SLICOT fails.
HankelReduction hankel_norm_reduction(const StateSpace& sys, int order, double alpha = 0);

}  // namespace flexlab
