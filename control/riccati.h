// Algebraic Riccati equations and LQ regulator gains (SLICOT SB02OD underneath).
//
// Continuous (CARE), stabilizing X = Xᵀ ≥ 0 of
//     AᵀX + XA − (XB + N) R⁻¹ (XB + N)ᵀ + Q = 0,          K = R⁻¹ (BᵀX + Nᵀ),
// closed loop ẋ = (A − BK) x has every eigenvalue in Re λ < 0.
// Discrete (DARE), stabilizing X of
//     X = AᵀXA − (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) + Q,   K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ),
// closed loop x⁺ = (A − BK) x has every eigenvalue in |λ| < 1.
// Both minimise Σ/∫ xᵀQx + 2xᵀNu + uᵀRu with u = −Kx. A is n×n, B n×m, Q n×n,
// R m×m, N n×m (cross term, zero if omitted). Units: X carries [cost]/[x]², K [u]/[x];
// closed-loop poles in rad/s (continuous) or dimensionless z (discrete).
//
// Inputs are checked (std::invalid_argument naming the argument): shapes, finite
// entries, Q − N R⁻¹ Nᵀ symmetric ≥ 0, R symmetric > 0. Solver failures and results
// that fail the checks below throw std::runtime_error explaining why (e.g. "(A,B) not
// stabilizable"); a returned X is always symmetric, ≥ 0, stabilizing, and has a small
// relative residual ‖Res‖_F / ‖Mag‖_F, Mag the sum of the terms' magnitudes, e.g. for
// the CARE Mag = |Aᵀ||X| + |X||A| + |XB+N||R⁻¹||XB+N|ᵀ + |Q|. Rounding the exact X to
// doubles leaves it at ~ε however the state is scaled; a wrong X makes it O(1).
//
// Method: symplectic state scaling x = S x̃ (S diagonal powers of two, exact; chosen by
// LAPACK dgebal on the Hamiltonian's magnitude pattern); SLICOT SB02OD (generalized
// Schur method on the extended pencil; it normalises Q, R, N itself, there is no
// scaling switch); Newton correction steps (SB03MD Lyapunov/Stein solves) while the
// residual halves. If that fails the checks and a stabilizing gain is at hand (K = 0
// for a stable A, or SB02OD's own K), Newton–Kleinman iteration from it is tried.
// Stiff models need all of this: 50 states with eigenvalues 1e-1…1e5 rad/s in physical
// coordinates (entries of A up to 1e10) make plain SB02OD fail (INFO=4) or return
// residuals of 1e-6…1; filter problems with noise on every DOF can defeat SB02OD even
// balanced, and are then solved by the Kleinman fallback.
#pragma once

#include <Eigen/Dense>

namespace flexlab {

enum class RiccatiKind { continuous, discrete };

struct RiccatiOptions {
  bool balance = true;          // symplectic power-of-two state scaling before SB02OD
  int newton_steps = 10;        // at most this many Newton correction steps after SB02OD
  int kleinman_iterations = 60; // fallback Newton–Kleinman iterations (0: no fallback)
  double max_residual = 1e-8;   // reject X whose relative residual exceeds this
};

struct RiccatiSolution {
  Eigen::MatrixXd X;                   // stabilizing solution, n×n symmetric ≥ 0
  Eigen::MatrixXd K;                   // optimal gain, m×n, u = −Kx
  Eigen::VectorXcd closed_loop_poles;  // eig(A − BK) by LAPACK dgeev (not SB02OD's pencil)
  double residual = 0;                 // relative residual ‖Res‖_F/‖Mag‖_F at X
  double componentwise_residual = 0;   // max_ij |Res_ij| / Mag_ij (stricter, diagnostic)
  double rcond = 0;                    // SB02OD's reciprocal condition of U₁ (X = U₂U₁⁻¹)
  const char* method = "";             // "SB02OD" or "Newton-Kleinman" (the fallback)
};

/// The full solve: X, K, poles and diagnostics. N may be empty (0×0) for no cross term.
RiccatiSolution solve_riccati(RiccatiKind kind, const Eigen::MatrixXd& A,
                              const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                              const Eigen::MatrixXd& R, const Eigen::MatrixXd& N,
                              const RiccatiOptions& options = {});

/// Stabilizing solution of the CARE (no cross term).
Eigen::MatrixXd solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);
/// Stabilizing solution of the CARE with cross term N.
Eigen::MatrixXd solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                           const Eigen::MatrixXd& N, const RiccatiOptions& options = {});

/// Stabilizing solution of the DARE (no cross term).
Eigen::MatrixXd solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);
/// Stabilizing solution of the DARE with cross term N.
Eigen::MatrixXd solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                           const Eigen::MatrixXd& N, const RiccatiOptions& options = {});

/// Relative residual ‖Res‖_F/‖Mag‖_F of the CARE / DARE at a given X (N may be empty);
/// inputs are validated as for the solvers. For tests and diagnostics.
double care_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                     const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                     const Eigen::MatrixXd& N, const Eigen::MatrixXd& X);
double dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                     const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                     const Eigen::MatrixXd& N, const Eigen::MatrixXd& X);

struct LqrGain {
  Eigen::MatrixXd K;                   // m×n, u = −Kx
  Eigen::MatrixXd X;                   // Riccati solution, n×n
  Eigen::VectorXcd closed_loop_poles;  // eig(A − BK)
};

/// Continuous LQR: K = R⁻¹(BᵀX + Nᵀ) for ẋ = Ax + Bu, cost ∫ xᵀQx + 2xᵀNu + uᵀRu dt.
LqrGain lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
            const Eigen::MatrixXd& R);
LqrGain lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
            const Eigen::MatrixXd& R, const Eigen::MatrixXd& N,
            const RiccatiOptions& options = {});

/// Discrete LQR: K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ) for x⁺ = Ax + Bu, cost Σ xᵀQx + 2xᵀNu + uᵀRu.
LqrGain dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
             const Eigen::MatrixXd& R);
LqrGain dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
             const Eigen::MatrixXd& R, const Eigen::MatrixXd& N,
             const RiccatiOptions& options = {});

}  // namespace flexlab
