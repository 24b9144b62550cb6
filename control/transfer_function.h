// A SISO rational transfer function as a StateSpace (control/state_space.h):
//
//   G(s) = (b_0 s^m + … + b_m) / (a_0 s^n + … + a_n),   m ≤ n (proper), a_0 ≠ 0,
//
// coefficients in descending powers of s (s: the Laplace variable, or z for Ts > 0).
// Realization: observable canonical form after normalizing a_0 = 1 —
//   A = [−a_1 1 0 …; −a_2 0 1 …; …; −a_n 0 … 0],  B = b̃_{1..n} − a_{1..n} b̃_0,
//   C = [1 0 … 0],  D = b̃_0  (b̃: b padded with leading zeros to n + 1 entries)
// — n states (not minimal if numerator and denominator share a root). Used for the
// thesis's weighting functions (eqs. 5-31 … 5-33, 5-37, 5-38), e.g.
// transfer_function({0.025, 0.125}, {1, 0.05}) = 0.025 (s + 5)/(s + 0.05).
// Units: G's [output]/[input]; the coefficients carry s's powers (s in 1/s).
#pragma once

#include <vector>

#include "control/state_space.h"

namespace flexlab {

/// Throws std::invalid_argument naming num or den for an empty, non-finite or improper
/// (more numerator than denominator coefficients after dropping leading zeros)
/// polynomial, or a zero denominator.
StateSpace transfer_function(const std::vector<double>& num, const std::vector<double>& den, double Ts = 0);

/// The polynomial (s − r_1)(s − r_2)…, descending coefficients, from real roots.
std::vector<double> poly_from_roots(const std::vector<double>& roots);

/// n copies of the SISO system w side by side: diag(w, …, w) (n ≥ 1).
StateSpace diagonal_repeat(const StateSpace& w, int n);

}  // namespace flexlab
