// Fitting a stable, minimum-phase SISO system to frequency-response data, over SLICOT
// SB10YD — the D-step of D-K iteration (thesis § 5.4.2): the μ bound's optimal scaling
// d(ω) > 0 at each frequency is replaced by a rational D(s) with |D(jω)| ≈ d(ω), so
// that D and D⁻¹ are both stable and can be wrapped around the generalized plant.
//
// SB10YD uses only the magnitude of its data: it maps the grid to the unit circle
// (bilinear, scaled), builds the minimum-phase phase by the complex cepstrum (log,
// IFFT, fold, FFT, exp), fits a rational model by least squares and reflects any
// unstable pole or zero (FLAG = 1), so (A, B, C, D) has order ≤ n with all poles and
// zeros in Re s < 0.
// Units: data dimensionless (a scaling); ω in rad/s.
#pragma once

#include <Eigen/Dense>

#include "control/state_space.h"

namespace flexlab {

struct DScaleFit {
  StateSpace D;              // SISO, stable and minimum phase, order ≤ the requested one
  double max_log_error = 0;  // max over the grid of |log10|D(jω_k)| − log10 d_k|
};

/// Fits magnitudes d (> 0, finite, one per omega; omega > 0 and increasing, at least
/// 2·order + 2 points) with a continuous stable minimum-phase system of order ≤ `order`
/// (0 … 20; 0: a constant), passed to SB10YD as real data. Throws std::invalid_argument
/// naming the field, std::runtime_error when SB10YD fails (INFO's meaning in the message).
DScaleFit fit_dscale(const Eigen::VectorXd& omega, const Eigen::VectorXd& d, int order);

}  // namespace flexlab
