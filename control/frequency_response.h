// Frequency response of a StateSpace (control/state_space.h), Bode data, log grids.
//
//   continuous  G(jω)      = C (jωI − A)⁻¹ B + D
//   discrete    G(e^{jωTs}) = C (zI − A)⁻¹ B + D,  z = e^{jωTs}  (periodic in ω with
//               period 2π/Ts; ω above the Nyquist frequency π/Ts is allowed and aliases)
// Method: A is balanced by exact powers of two (control/balance.h; B, C scaled to
// match), then SLICOT TB05AD reduces it once to upper Hessenberg form H₀ = QᵀÃQ
// (B̃ ← QᵀB̃, C̃ ← C̃Q) and for every frequency solves the complex Hessenberg system
// (freq·I − H₀) X = B̃ in O(n²) and forms C̃X; freq = jω, or z for a discrete system.
// TB05AD returns C(freq·I − A)⁻¹B only; D is added here. A frequency at (or
// numerically at: reciprocal condition of freq·I − A below ε) a pole of sys throws
// std::invalid_argument naming omega / omegas[k] — e.g. ω = 0 for an integrator.
// Accuracy: backward stable (~ε relative for well-scaled data). A stiff model in
// physical coordinates (entries of A to ω_max² ≈ 1e10) defines its slow modes only to
// δ(ω_k²) ≈ ε·ω_max², so near a slow, lightly damped resonance G itself is uncertain by
// ~ε·ω_max²/(2ζ ω_k²) relative (1e-4 … 1e-2 for 0.1 rad/s, ζ = 0.01); no method on A can
// do better there (tests/control/test_lti_frequency_response.cpp holds the result to
// that first-order bound, and to 1e-10 away from the slow modes).
// Limits: n ≤ 4000 states (TB05AD needs n² complex workspace), and
// outputs·inputs·frequencies ≤ 1e8 stored values.
// Units: ω in rad/s, G in [output]/[input], magnitude in dB (20·log10|G|), phase in
// degrees.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "control/state_space.h"

namespace flexlab {

/// G at one frequency omega [rad/s] (finite; any sign), outputs × inputs.
Eigen::MatrixXcd frequency_response(const StateSpace& sys, double omega);

/// G at each of omegas [rad/s] (finite, any order); one Hessenberg reduction for all.
std::vector<Eigen::MatrixXcd> frequency_response(const StateSpace& sys,
                                                 const Eigen::VectorXd& omegas);

/// Bode data of one input → output pair.
struct Bode {
  Eigen::VectorXd omega;         // [rad/s]
  Eigen::VectorXd magnitude_db;  // 20·log10|G_{output,input}(jω)| [dB] (−inf where G = 0)
  Eigen::VectorXd phase_deg;     // arg G [deg], continuous along omega: it starts in
                                 // (−180, 180] at omegas(0); between grid points it is
                                 // followed by bisection wherever it turns by ≥ 90°, so
                                 // a lightly damped pole pair stepped over counts −180°,
                                 // a minimum-phase zero pair +180° (not a guess of ±180°)
};

/// Bode data of G(output, input) over omegas (> 0, strictly increasing). output and
/// input are 0-based indices.
Bode bode(const StateSpace& sys, int output, int input, const Eigen::VectorXd& omegas);

/// n points 10^lo_exp … 10^hi_exp equally spaced in log10 (n ≥ 1; n = 1: 10^lo_exp;
/// n ≤ 1e7), e.g. logspace(-1, 3, 200) rad/s. Both ends exact.
Eigen::VectorXd logspace(double lo_exp, double hi_exp, int n);

/// The grid omegas (> 0, increasing) with the damped frequency Im λ of every lightly
/// damped pole (ζ = −Re λ/|λ| < zeta_max) of each system inside [omegas(0), omegas(end)]
/// added, sorted, duplicates (to 1e-12 relative) removed: a peak of a mode with ζ ≪ 1
/// is ~1/(2ζ) high and ~2ζω wide, and a log grid steps over it.
Eigen::VectorXd with_resonances(const Eigen::VectorXd& omegas, const std::vector<const StateSpace*>& systems,
                                double zeta_max = 0.2);

}  // namespace flexlab
