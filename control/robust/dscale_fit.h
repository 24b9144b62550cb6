// Fitting a stable, minimum-phase SISO system to frequency-response data, over SLICOT
// SB10YD — the D-step of D-K iteration (thesis § 5.4.2): the μ bound's optimal scaling
// d(ω) > 0 at each frequency is replaced by a rational D(s) with |D(jω)| ≈ d(ω), so
// that D and D⁻¹ are both stable and can be wrapped around the generalized plant.
//
// SB10YD uses only the magnitude of its data: it maps the grid to the unit circle
// (bilinear, scaled), builds the minimum-phase phase by the complex cepstrum (log,
// IFFT, fold, FFT, exp), fits a rational model by least squares and reflects any
// unstable pole or zero (FLAG = 1), so (A, B, C, D) has order ≤ n with all poles and
// zeros in Re s < 0. The returned order can be smaller than requested (SB10YD's minimal
// realization: constant data give a static gain at any order), and D(∞) > 0 (the sign
// of SB10YD's D, which does not change |D(jω)|, is normalized). ω is divided by
// sqrt(ω_1·ω_L) before the call (SB10YD's bilinear map then has α = 1 for any unit of
// ω) and the fit is scaled back. Accuracy: SB10YD interpolates log d linearly between
// the samples and resamples on 2048 points of the half circle, so the fit of exact
// order-n data is limited by the grid density: ~5e-3 relative for ζ = 0.2 complex
// zeros on 150 points over 5 decades, ~5e-4 for real poles and zeros
// (tests/control/robust/test_dscale_fit.cpp).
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
/// 2·order + 2 and at most 100000 points) with a continuous stable minimum-phase system of order ≤ `order`
/// (0 … 20), passed to SB10YD as real data (RFRDAT = d, IFRDAT = 0). Order 0 does not
/// call SB10YD: it is the constant sqrt(min d · max d), which minimizes max_log_error
/// (SB10YD's N = 0 branch, a least-squares fit of the real part of its minimum-phase
/// data, does worse by that measure). Throws std::invalid_argument naming the field,
/// std::runtime_error when SB10YD fails (INFO's meaning in the message).
DScaleFit fit_dscale(const Eigen::VectorXd& omega, const Eigen::VectorXd& d, int order);

}  // namespace flexlab
