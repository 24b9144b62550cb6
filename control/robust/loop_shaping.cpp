#include "control/robust/loop_shaping.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/interconnect.h"
#include "control/matrix_checks.h"
#include "control/riccati.h"
#include "control/robust/hinf_norm.h"

// SLICOT 5.0, Fortran calling convention (see control/riccati.cpp): arguments by
// pointer, column-major arrays, LOGICAL = 4-byte int. SB10ID has no CHARACTER argument.
extern "C" {
void sb10id_(const int* n, const int* m, const int* np, const double* a, const int* lda,
             const double* b, const int* ldb, const double* c, const int* ldc, const double* d,
             const int* ldd, const double* factor, int* nk, double* ak, const int* ldak,
             double* bk, const int* ldbk, double* ck, const int* ldck, double* dk,
             const int* lddk, double* rcond, int* iwork, double* dwork, const int* ldwork,
             int* bwork, int* info);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

// SB10ID's workspace is ~14 n² doubles (+ (m + p)²); 2000 states need ~450 MB.
constexpr Index kMaxStates = 2000;

std::string info_meaning(int info) {
  switch (info) {
    case 1:
      return "the X-Riccati equation was not solved (the shaped plant is not stabilizable, or "
             "numerical difficulties)";
    case 2:
      return "the Z-Riccati equation was not solved (the shaped plant is not detectable, or "
             "numerical difficulties)";
    case 3: return "an eigenvalue or singular value iteration did not converge";
    case 4: return "I - D*Dk is singular";
    case 5: return "I - Dk*D is singular";
    case 6: return "the closed-loop system is unstable";
    default:
      return "illegal argument " + std::to_string(-info) + " (internal error of the flexlab wrapper)";
  }
}

/// SB10ID's positive-feedback controller for Gs (n ≥ 1 states).
StateSpace call_sb10id(const char* where, const StateSpace& Gs, double factor) {
  const int n = static_cast<int>(num_states(Gs));
  const int m = static_cast<int>(num_inputs(Gs)), np = static_cast<int>(num_outputs(Gs));
  const int lda = std::max(1, n), ldb = lda, ldc = std::max(1, np), ldd = ldc;
  const int ldak = lda, ldbk = lda, ldck = std::max(1, m), lddk = ldck;
  // LDWORK ≥ 4n² + m² + p² + 2mn + np·n + 4n + max(6n² + 5 + max(1, 4n² + 8n), n·np + 2n)
  // (SB10ID's documentation and source); extra room for LAPACK's blocking.
  const int minwrk = 4 * n * n + m * m + np * np + 2 * m * n + n * np + 4 * n +
                     std::max(6 * n * n + 5 + std::max(1, 4 * n * n + 8 * n), n * np + 2 * n);
  const int ldwork = minwrk + 64 * (2 * n + m + np);
  std::vector<int> iwork(static_cast<std::size_t>(std::max({2 * n, n * n, m, np, 1})));
  std::vector<int> bwork(static_cast<std::size_t>(2 * n));
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  MatrixXd ak(n, n), bk(n, np), ck(m, n), dk(m, np);
  double rcond[2] = {0, 0};
  int nk = 0, info = 0;
  sb10id_(&n, &m, &np, Gs.A.data(), &lda, Gs.B.data(), &ldb, Gs.C.data(), &ldc, Gs.D.data(), &ldd,
          &factor, &nk, ak.data(), &ldak, bk.data(), &ldbk, ck.data(), &ldck, dk.data(), &lddk, rcond,
          iwork.data(), dwork.data(), &ldwork, bwork.data(), &info);
  if (info != 0)
    throw std::runtime_error(std::string(where) + ": SLICOT SB10ID INFO=" + std::to_string(info) + ": " +
                             info_meaning(info) + " (factor " + num(factor, 6) + ")");
  if (nk < 0 || nk > n)
    throw std::runtime_error(std::string(where) + ": SLICOT SB10ID returned controller order " +
                             std::to_string(nk) + " for a shaped plant of order " + std::to_string(n) +
                             " (internal error)");
  // Ak is NK×NK, Bk NK×NP, Ck M×NK in the leading parts of the N-sized arrays.
  return StateSpace{ak.topLeftCorner(nk, nk), bk.topRows(nk), ck.leftCols(nk), dk, 0};
}

/// γ_min = √(1 + λ_max(XZ)) from the normalized coprime factor Riccati equations of
/// (A, B, C, D) (McFarlane–Glover; the same as SB10ID's, solved here by solve_care):
///   X: LQ regulator for ∫ yᵀy + uᵀu,  Q = CᵀC, R = I + DᵀD, N = CᵀD;
///   Z: its dual (filter), A → Aᵀ, B → Cᵀ, Q = BBᵀ, R = I + DDᵀ, N = BDᵀ.
/// Returns 0 when either solve fails its own checks (the guard is then skipped).
double gamma_min(const StateSpace& Gs) {
  const Index m = num_inputs(Gs), p = num_outputs(Gs);
  try {
    const MatrixXd X = solve_care(Gs.A, Gs.B, Gs.C.transpose() * Gs.C,
                                  MatrixXd::Identity(m, m) + Gs.D.transpose() * Gs.D,
                                  Gs.C.transpose() * Gs.D);
    const MatrixXd Z = solve_care(Gs.A.transpose(), Gs.C.transpose(), Gs.B * Gs.B.transpose(),
                                  MatrixXd::Identity(p, p) + Gs.D * Gs.D.transpose(),
                                  Gs.B * Gs.D.transpose());
    const Eigen::VectorXcd ev = (X * Z).eigenvalues();  // real, ≥ 0 in exact arithmetic
    return std::sqrt(1 + std::max(0.0, ev.real().maxCoeff()));
  } catch (const std::runtime_error&) {
    return 0;
  }
}

void require_continuous(const char* where, const StateSpace& s, const char* name) {
  if (is_discrete(s))
    fail_argument(where, std::string(name) + ".Ts = " + num(s.Ts, 6) +
                             " s: loop shaping (SB10ID) is continuous-time; " + name +
                             " must be continuous (Ts = 0)");
}

}  // namespace

LoopShaping loop_shaping(const StateSpace& G, const StateSpace& W1, const StateSpace& W2,
                         double factor) {
  const char* where = "loop_shaping";
  validate(G, where, "G");
  validate(W1, where, "W1");
  validate(W2, where, "W2");
  require_continuous(where, G, "G");
  require_continuous(where, W1, "W1");
  require_continuous(where, W2, "W2");
  const Index m = num_inputs(G), p = num_outputs(G);
  if (num_inputs(W1) != m || num_outputs(W1) != m)
    fail_argument(where, "W1 is " + std::to_string(num_outputs(W1)) + "x" + std::to_string(num_inputs(W1)) +
                             " (outputs x inputs), expected " + std::to_string(m) + "x" + std::to_string(m) +
                             " (the pre-compensator drives G's " + std::to_string(m) + " inputs)");
  if (num_inputs(W2) != p || num_outputs(W2) != p)
    fail_argument(where, "W2 is " + std::to_string(num_outputs(W2)) + "x" + std::to_string(num_inputs(W2)) +
                             " (outputs x inputs), expected " + std::to_string(p) + "x" + std::to_string(p) +
                             " (the post-compensator reads G's " + std::to_string(p) + " outputs)");
  if (!(std::isfinite(factor) && factor >= 1))
    fail_argument(where, "factor must be finite and >= 1 (1: optimal, > 1: gamma = factor * gamma_min), is " +
                             num(factor));

  LoopShaping r;
  r.shaped_plant = series(series(W1, G), W2);  // G_s = W2 G W1
  const Index n = num_states(r.shaped_plant);
  if (n == 0)
    fail_argument(where, "the shaped plant W2 G W1 has no states (G, W1 and W2 are static gains): "
                         "SB10ID needs a dynamic plant");
  if (n > kMaxStates)
    fail_argument(where, "the shaped plant W2 G W1 has " + std::to_string(n) +
                             " states, more than the limit of " + std::to_string(kMaxStates));

  // SB10ID: u = K y (positive feedback); ours: u = −K_s y, K_s = −K_SB10ID.
  StateSpace Ks = call_sb10id(where, r.shaped_plant, factor);
  Ks.C = -Ks.C;
  Ks.D = -Ks.D;
  r.shaped_controller = Ks;
  r.controller = series(series(W2, Ks), W1);  // K = W1 K_s W2: y → W2 → K_s → W1 → u

  // The four-block closed loop [I; K_s](I + G_s K_s)⁻¹[I  G_s] as F_l(P, −K_s) with
  // w = [d_y; d_u], z = [v; −u], y = v, v = d_y + G_s (d_u + u): then v = (I + G_s K_s)⁻¹
  // (d_y + G_s d_u) and −u = K_s v. (The sign of z's second block does not change the norm.)
  const StateSpace& Gs = r.shaped_plant;
  const Index ng = n;
  StateSpace P;
  P.A = Gs.A;
  P.B = MatrixXd::Zero(ng, p + 2 * m);
  P.B.middleCols(p, m) = Gs.B;
  P.B.rightCols(m) = Gs.B;
  P.C = MatrixXd::Zero(2 * p + m, ng);
  P.C.topRows(p) = Gs.C;
  P.C.bottomRows(p) = Gs.C;
  P.D = MatrixXd::Zero(2 * p + m, p + 2 * m);
  for (const Index row : {Index(0), p + m}) {
    P.D.block(row, 0, p, p).setIdentity();
    P.D.block(row, p, p, m) = Gs.D;
    P.D.block(row, p + m, p, m) = Gs.D;
  }
  P.D.block(p, p + m, m, m) = -MatrixXd::Identity(m, m);
  StateSpace minus_Ks = Ks;
  minus_Ks.C = -minus_Ks.C;
  minus_Ks.D = -minus_Ks.D;
  const StateSpace four_block = lower_lft(P, minus_Ks, static_cast<int>(p), static_cast<int>(m));
  if (!is_stable(four_block)) {
    const Eigen::VectorXcd ev = poles(four_block);
    throw std::runtime_error(std::string(where) + ": the closed loop of W2 G W1 with the SB10ID controller "
                             "is not stable (largest pole real part " + num(ev.real().maxCoeff()) + " rad/s)");
  }
  r.gamma = hinf_norm(four_block).norm;
  r.margin = 1 / r.gamma;
  // SB10ID's controller achieves ‖·‖∞ ≤ factor·γ_min. At factor = 1 the optimal
  // controller is a descriptor system whose singular part SB10JD removes by a rank
  // decision relative to ‖E‖; when E is ~0 altogether (e.g. one state, whose optimal
  // controller is static) it keeps a state at ~−1/ε with zero gains: K_s ≈ 0. Guard.
  const double gmin = gamma_min(Gs);
  if (gmin > 0 && !(r.gamma <= factor * gmin * (1 + 1e-6)))
    throw std::runtime_error(std::string(where) + ": SLICOT SB10ID returned a controller achieving gamma = " +
                             num(r.gamma, 6) + ", above factor * gamma_min = " + num(factor * gmin, 6) +
                             " (gamma_min = sqrt(1 + rho(XZ)) = " + num(gmin, 6) +
                             "): the optimal controller's order reduction failed numerically; use "
                             "factor > 1 (e.g. 1.0001 or 1.1)");
  return r;
}

}  // namespace flexlab
