// Continuous ↔ discrete conversion of a StateSpace (control/state_space.h).
//
// Zero-order hold (exact for inputs held constant over each period Ts):
//     exp([A B; 0 0]·Ts) = [Ad Bd; 0 I],   Ad = e^{A Ts},  Bd = ∫₀^Ts e^{As} ds B,
//     Cd = C, Dd = D; the state keeps its meaning, x[k] = x(k·Ts).
// The exponential is taken after exact power-of-two balancing (control/balance.h):
// stiff models in physical coordinates (entries of A up to 1e10, ω_max·Ts ≫ 1) then
// discretise accurately: for 25 modes 0.1 … 1e5 rad/s at Ts = 1 ms every block of Ad, Bd
// matches the modal closed form to < 1e-11 relative (unbalanced: ~5e-10).
//
// Tustin (bilinear), s = α (z − 1)/(z + 1), α = 2/Ts, or with prewarping at ω_p
// α = ω_p / tan(ω_p Ts/2), so that G_d(e^{jω_p Ts}) = G(jω_p) exactly. With
// F = αI − A:
//     Ad = F⁻¹(αI + A),  Bd = 2 F⁻¹ B,  Cd = α C F⁻¹,  Dd = D + C F⁻¹ B,
// (for α = 2/Ts the realisation of scipy/MATLAB: x[k] ≈ x(k·Ts) as Ts → 0). Stable
// continuous poles map inside the unit circle; a pole at s = α makes F singular.
// d2c_tustin inverts it: A = α (Ad − I)(Ad + I)⁻¹ (a pole at z = −1 is an error).
// Units: Ts in s, ω_p in rad/s; A, B, C, D keep those of the model.
#pragma once

#include "control/state_space.h"

namespace flexlab {

/// Exact ZOH discretisation of a continuous sys at period Ts > 0. Throws
/// std::invalid_argument naming the argument for a discrete sys, bad Ts, or if
/// e^{A·Ts} overflows (an unstable mode with Re λ·Ts ≳ 700).
StateSpace c2d_zoh(const StateSpace& sys, double Ts);

/// Tustin (bilinear) discretisation; prewarp_rad_s = 0: no prewarping, otherwise
/// 0 < prewarp_rad_s < π/Ts. Throws std::invalid_argument for a discrete sys, bad Ts,
/// bad prewarp_rad_s, or a pole of sys at s = α (αI − A singular).
StateSpace c2d_tustin(const StateSpace& sys, double Ts, double prewarp_rad_s = 0);

/// Inverse of c2d_tustin for a discrete sys (same α: 2/sys.Ts, or the prewarped one).
/// Throws std::invalid_argument for a continuous sys or a pole at z = −1.
StateSpace d2c_tustin(const StateSpace& sys, double prewarp_rad_s = 0);

}  // namespace flexlab
