// Test fixtures for the control/ LTI tests: seeded random matrices and a stiff
// flexible-structure model.
//
// stiff_structure(): `modes` lightly damped modes, natural frequencies ω_k log-spaced
// in [w_lo, w_hi] rad/s, damping ratio ζ, mixed by a random orthogonal mode-shape
// matrix Φ (unit masses): K = Φ diag(ω²) Φᵀ, C = Φ diag(2ζω) Φᵀ,
//     x = [positions; velocities],  A = [0 I; −K −C],  B = [0; Φ b],
//     H = rows of [I 0] picking the first and last position (two displacement sensors).
// Entries of A span 1…w_hi², as in a beam model in physical coordinates.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>

#include "control/state_space.h"

namespace flexlab::test {

inline Eigen::MatrixXd M1(double v) { return Eigen::MatrixXd::Constant(1, 1, v); }

/// f() must throw std::invalid_argument whose message contains `needle`.
template <class F>
void expect_invalid(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected std::invalid_argument mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

/// C (zI − A)⁻¹ B + D by a dense complex LU (no balancing, no Hessenberg form): an
/// independent evaluation of a transfer matrix at s or z.
inline Eigen::MatrixXcd tf_at(const StateSpace& s, std::complex<double> z) {
  using cd = std::complex<double>;
  const Eigen::Index n = s.A.rows();
  const Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(n, n) - s.A.cast<cd>();
  return s.C.cast<cd>() * M.partialPivLu().solve(s.B.cast<cd>()) + s.D.cast<cd>();
}

inline Eigen::MatrixXd randn(Eigen::Index r, Eigen::Index c, std::mt19937& rng) {
  std::normal_distribution<double> d(0.0, 1.0);
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) M(i, j) = d(rng);
  return M;
}

inline Eigen::MatrixXd random_orthogonal(Eigen::Index n, std::mt19937& rng) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(randn(n, n, rng));
  return qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
}

struct StiffStructure {
  Eigen::MatrixXd A, B, H;
  Eigen::VectorXd omega;  // natural frequencies [rad/s]
  Eigen::MatrixXd Phi;    // mode shapes (orthogonal, unit masses)
};

inline StiffStructure stiff_structure(int modes, double w_lo, double w_hi, double zeta,
                                      unsigned seed) {
  std::mt19937 rng(seed);
  const Eigen::Index k = modes;
  Eigen::VectorXd w(k);
  for (Eigen::Index i = 0; i < k; ++i)
    w(i) = w_lo * std::pow(w_hi / w_lo, k > 1 ? double(i) / double(k - 1) : 0.0);
  const Eigen::MatrixXd Phi = random_orthogonal(k, rng);
  const Eigen::MatrixXd K = Phi * w.array().square().matrix().asDiagonal() * Phi.transpose();
  const Eigen::MatrixXd C = Phi * (2 * zeta * w).asDiagonal() * Phi.transpose();
  StiffStructure s;
  s.omega = w;
  s.Phi = Phi;
  s.A = Eigen::MatrixXd::Zero(2 * k, 2 * k);
  s.A.topRightCorner(k, k).setIdentity();
  s.A.bottomLeftCorner(k, k) = -K;
  s.A.bottomRightCorner(k, k) = -C;
  s.B = Eigen::MatrixXd::Zero(2 * k, 1);
  s.B.bottomRows(k) = Phi * (Eigen::VectorXd::Ones(k) + 0.3 * randn(k, 1, rng));
  s.H = Eigen::MatrixXd::Zero(2, 2 * k);
  s.H(0, 0) = 1;
  s.H(1, k - 1) = 1;
  return s;
}

}  // namespace flexlab::test
