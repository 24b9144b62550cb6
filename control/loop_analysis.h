// Loop analysis of a discrete single-input closed loop: the plant P (x⁺ = A x + B u,
// y = C x, one input u, D = 0 as a zero-order-hold plant has) under the law K
// (control/controller.h linear_law: x_c⁺ = A_K x_c + B_K y, u = C_K x_c + D_K y).
//
//   closed-loop poles   eig [A + B D_K C, B C_K; B_K C, A_K]   (z-plane; |z| ≥ 1: unstable)
//   loop gain           L(z) = −K(z) P(z), broken at the plant input (1 + L = 0 on the
//                       closed-loop poles), over ω on the unit circle z = e^{jωTs}
//   gain margin         −|L|_dB where arg L crosses −180° (mod 360°): the smallest over
//                       the crossings, at phase_crossover [rad/s]; +inf if none
//   phase margin        180° + arg L (into (−180°, 180°]) where |L| crosses 0 dB: the
//                       smallest over the crossings, at gain_crossover [rad/s]; +inf if none
// Crossings are interpolated linearly (in log ω) between grid points of omegas; the loop
// gain's phase is continuous along the grid (control/frequency_response.h bode).
// Units: ω in rad/s, magnitudes in dB, phases in degrees.
#pragma once

#include <Eigen/Dense>
#include <limits>

#include "control/frequency_response.h"
#include "control/state_space.h"

namespace flexlab {

struct LoopAnalysis {
  Eigen::VectorXcd poles;  // the closed loop's, z-plane
  int unstable = 0;        // poles with |z| > 1 + 1e-9
  Bode loop;               // L = −K P at the plant input over omegas
  double gain_margin_db = std::numeric_limits<double>::infinity();
  double phase_crossover = std::numeric_limits<double>::quiet_NaN();  // [rad/s]
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double gain_crossover = std::numeric_limits<double>::quiet_NaN();   // [rad/s]
};

/// plant: discrete (Ts > 0), one input, D = 0; law: the same Ts, plant outputs in, one
/// output. omegas > 0, increasing, below the Nyquist frequency π/Ts. Throws
/// std::invalid_argument naming the argument for other shapes.
LoopAnalysis analyse_loop(const StateSpace& plant, const StateSpace& law, const Eigen::VectorXd& omegas);

}  // namespace flexlab
