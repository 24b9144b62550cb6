// Time responses of a StateSpace (control/state_space.h): step, impulse, and the
// simulation of a discrete system for a given input sequence (lsim).
//
// Samples t_i = i·dt, i = 0 … N−1, N = ⌊t_end/dt⌋ + 1 (t computed, never accumulated),
// zero initial state. y[k] holds the response to input k alone, outputs × N.
// Continuous systems are sampled exactly, not integrated:
//   step     u_k(t) = 1 for t ≥ 0 is constant, so the ZOH model (c2d_zoh at dt) gives
//            y(t_i) exactly: x_{i+1} = Ad x_i + Bd e_k,  y(t_i) = C x_i + D e_k.
//   impulse  y(t) = C e^{At} B e_k for t ≥ 0 (x(0⁺) = B e_k); the D·δ(t) term is
//            EXCLUDED (it is not a function), so y(0) = C B e_k.
// Discrete systems (Ts > 0) are simulated per sample and dt must be sys.Ts (or 0):
//   step     u[i] = 1 for i ≥ 0;
//   impulse  the unit-area pulse u[0] = 1/Ts, u[i] = 0 for i ≥ 1 (as MATLAB and
//            python-control), so y[0] = D e_k/Ts includes D, Ts·Σ y = step, and for a
//            ZOH model y[i] ≈ the continuous impulse response for small Ts.
// Accuracy: each period is exact to ~ε (c2d_zoh balances first); a stiff model in
// physical coordinates carries its own data uncertainty in the slow modes (see
// frequency_response.h), which accumulates as a phase error over long horizons.
// Limits (std::invalid_argument naming the argument): N ≤ 1e7 samples, and the stored
// entries outputs·inputs·N (step, impulse) or outputs·N (simulate) ≤ 1e8 (800 MB).
// Units: t, t_end, dt in s; y in the output's units (per unit input; impulse: per
// unit input·s).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "control/state_space.h"

namespace flexlab {

/// At most this many samples per response.
inline constexpr double kMaxResponseSamples = 1e7;
/// At most this many stored output values per call.
inline constexpr double kMaxResponseEntries = 1e8;

struct TimeResponse {
  Eigen::VectorXd t;              // N sample times [s]
  std::vector<Eigen::MatrixXd> y;  // y[k] is outputs × N for input k
};

/// Unit step on each input in turn, 0 ≤ t ≤ t_end, sampled every dt.
TimeResponse step_response(const StateSpace& sys, double t_end, double dt);

/// Unit impulse on each input in turn (see above for D and for discrete systems).
TimeResponse impulse_response(const StateSpace& sys, double t_end, double dt);

/// lsim for a discrete system: x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k],
/// k = 0 … N−1. u is inputs × N, x0 the initial state (n entries; empty = zeros).
/// Returns outputs × N.
Eigen::MatrixXd simulate(const StateSpace& discrete_sys, const Eigen::MatrixXd& u,
                         const Eigen::VectorXd& x0);

}  // namespace flexlab
