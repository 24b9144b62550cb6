#include "control/riccati.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/balance.h"
#include "control/eigenvalues.h"
#include "control/lyapunov.h"
#include "control/matrix_checks.h"

// SLICOT 5.0 and LAPACK, Fortran calling convention: every argument by pointer,
// column-major arrays, LOGICAL = 4-byte int, hidden CHARACTER lengths (size_t in
// gfortran ≥ 8) appended after the regular arguments.
extern "C" {
void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
             const char* jobl, const char* sort, const int* n, const int* m, const int* p,
             const double* a, const int* lda, const double* b, const int* ldb, double* q,
             const int* ldq, double* r, const int* ldr, double* l, const int* ldl,
             double* rcond, double* x, const int* ldx, double* alfar, double* alfai,
             double* beta, double* s, const int* lds, double* t, const int* ldt, double* u,
             const int* ldu, const double* tol, int* iwork, double* dwork, const int* ldwork,
             int* bwork, int* info, std::size_t dico_len, std::size_t jobb_len,
             std::size_t fact_len, std::size_t uplo_len, std::size_t jobl_len,
             std::size_t sort_len);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

[[noreturn]] void solver_fail(const char* where, const std::string& what) {
  throw std::runtime_error(std::string(where) + ": " + what);
}

/// Validated, symmetrized copies of the data (N always n×m, zero if not given).
struct Problem {
  MatrixXd A, B, Q, R, N;
  bool has_N = false;
  Eigen::LLT<MatrixXd> R_llt;
  MatrixXd R_inv;
};

Problem check_inputs(const char* where, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                     const MatrixXd& R, const MatrixXd& N) {
  require_square(where, "A", A);
  require_finite(where, "A", A);
  const Index n = A.rows();
  if (B.rows() != n)
    throw std::invalid_argument(std::string(where) + ": B has " + std::to_string(B.rows()) +
                                " rows, A has " + std::to_string(n));
  if (B.cols() == 0) throw std::invalid_argument(std::string(where) + ": B has no columns");
  require_finite(where, "B", B);
  const Index m = B.cols();
  const std::string nn = "A is " + std::to_string(n) + "x" + std::to_string(n);
  require_shape(where, "Q", Q, n, n, nn);
  require_finite(where, "Q", Q);
  require_shape(where, "R", R, m, m, "B has " + std::to_string(m) + " columns");
  require_finite(where, "R", R);
  require_symmetric_pd(where, "R", R);
  const bool has_N = N.size() != 0;
  if (has_N) {
    require_shape(where, "N", N, n, m, "n x m with " + nn + ", B n x " + std::to_string(m));
    require_finite(where, "N", N);
  }
  if (n > 100000) throw std::invalid_argument(std::string(where) + ": A is too large");

  Problem p;
  p.A = A;
  p.B = B;
  p.R = 0.5 * (R + R.transpose());
  p.N = has_N ? N : MatrixXd::Zero(n, m);
  p.has_N = has_N && p.N.cwiseAbs().maxCoeff() > 0;
  p.R_llt.compute(p.R);
  if (p.R_llt.info() != Eigen::Success)
    throw std::invalid_argument(std::string(where) + ": R must be positive definite");
  p.R_inv = p.R_llt.solve(MatrixXd::Identity(m, m));
  if (!is_symmetric(Q))
    throw std::invalid_argument(std::string(where) +
                                ": Q must be symmetric positive semidefinite (it is not symmetric)");
  p.Q = 0.5 * (Q + Q.transpose());
  if (p.has_N) {
    const MatrixXd Qt = p.Q - p.N * p.R_llt.solve(p.N.transpose());
    require_symmetric_psd(where, "Q - N R^-1 N^T", 0.5 * (Qt + Qt.transpose()));
  } else {
    require_symmetric_psd(where, "Q", p.Q);
  }
  return p;
}

/// Diagonal power-of-two scaling s (x = diag(s) x̃) that balances the Hamiltonian
/// H = [Ã −G; −Q̃ −Ãᵀ] (Ã = A − BR⁻¹Nᵀ, G = BR⁻¹Bᵀ, Q̃ = Q − NR⁻¹Nᵀ) while keeping
/// it Hamiltonian: dgebal gives D with D⁻¹|H|D balanced; the structure-preserving
/// choice diag(S, S⁻¹) ≈ D takes log₂ S = round((log₂ D₁ − log₂ D₂)/2).
/// The same pattern is used for the discrete (symplectic) case.
VectorXd symplectic_scaling(const Problem& p) {
  const Index n = p.A.rows();
  const MatrixXd RinvBt = p.R_llt.solve(p.B.transpose());
  const MatrixXd At = p.A - p.B * p.R_llt.solve(p.N.transpose());
  const MatrixXd G = p.B * RinvBt;
  const MatrixXd Qt = p.Q - p.N * p.R_llt.solve(p.N.transpose());
  MatrixXd M(2 * n, 2 * n);
  M << At.cwiseAbs(), G.cwiseAbs(), Qt.cwiseAbs(), At.transpose().cwiseAbs();
  M.diagonal().setZero();
  const VectorXd d = balancing_scaling(M);
  VectorXd s = VectorXd::Ones(n);
  for (Index i = 0; i < n; ++i) {
    if (!(d(i) > 0) || !(d(n + i) > 0)) continue;
    const double e = std::round(0.5 * (std::log2(d(i)) - std::log2(d(n + i))));
    s(i) = std::ldexp(1.0, static_cast<int>(std::clamp(e, -300.0, 300.0)));
  }
  return s;
}

std::string info_message(int info, RiccatiKind kind, double rcond) {
  const bool c = kind == RiccatiKind::continuous;
  const std::string boundary = c ? "imaginary axis" : "unit circle";
  switch (info) {
    case 1:
      return "SB02OD INFO=1: the extended matrix pencil is singular, possibly due to rounding "
             "(R or the joint weight [Q N; N^T R] is numerically singular relative to the data)";
    case 2:
      return std::string("SB02OD INFO=2: the QZ algorithm failed to converge on the ") +
             (c ? "Hamiltonian" : "symplectic") + " pencil";
    case 3:
      return "SB02OD INFO=3: reordering of the generalized eigenvalues failed (eigenvalues too "
             "close to each other or to the " + boundary + ")";
    case 4:
      return "SB02OD INFO=4: after reordering, rounding moved eigenvalues across the " + boundary +
             ": the pencil has eigenvalues on or very near the " + boundary +
             "; no (well-conditioned) stabilizing solution: (A,B) nearly not stabilizable or (Q,A) "
             "with a nearly unobservable mode on the " + boundary;
    case 5:
      return "SB02OD INFO=5: the pencil does not have n stable eigenvalues (some lie on the " +
             boundary + "): no stabilizing solution: (A,B) not stabilizable or (Q,A) has an "
             "unobservable mode on the " + boundary;
    case 6:
      return "SB02OD INFO=6: no stabilizing solution: (A,B) not stabilizable (the first block U1 "
             "of the stable deflating subspace is singular, rcond " + num(rcond) +
             "; X = U2 U1^-1 does not exist)";
    default:
      return "SB02OD INFO=" + std::to_string(info) +
             ": illegal argument (internal error of the flexlab wrapper)";
  }
}

/// Calls SB02OD on already scaled data; returns X (n×n) and rcond.
MatrixXd call_sb02od(const char* where, RiccatiKind kind, const MatrixXd& A, const MatrixXd& B,
                     MatrixXd Q, MatrixXd R, MatrixXd N, bool has_N, double& rcond) {
  const int n = static_cast<int>(A.rows());
  const int m = static_cast<int>(B.cols());
  const int p = 0;  // only used for factored Q/R
  const char dico = kind == RiccatiKind::continuous ? 'C' : 'D';
  const char jobl = has_N ? 'N' : 'Z';
  const int lda = n, ldb = n, ldq = n, ldr = m, ldx = n;
  const int ldl = has_N ? n : 1;
  const int nnm = 2 * n + m;
  const int lds = nnm, ldt = nnm, ldu = 2 * n;
  const int ldwork = std::max({14 * n + 23, 16 * n, nnm, 3 * m, 64 * nnm});
  if (!has_N) N = MatrixXd::Zero(1, 1);
  MatrixXd X(n, n);
  std::vector<double> alfar(2 * n), alfai(2 * n), beta(2 * n);
  std::vector<double> S(static_cast<std::size_t>(lds) * nnm);
  std::vector<double> T(static_cast<std::size_t>(ldt) * 2 * n);
  std::vector<double> U(static_cast<std::size_t>(ldu) * 2 * n);
  std::vector<int> iwork(std::max({1, m, 2 * n}));
  std::vector<double> dwork(ldwork);
  std::vector<int> bwork(2 * n);
  const double tol = 0.0;  // SLICOT default: machine epsilon
  int info = 0;
  rcond = 0;
  sb02od_(&dico, "B", "N", "U", &jobl, "S", &n, &m, &p, A.data(), &lda, B.data(), &ldb, Q.data(),
          &ldq, R.data(), &ldr, N.data(), &ldl, &rcond, X.data(), &ldx, alfar.data(), alfai.data(),
          beta.data(), S.data(), &lds, T.data(), &ldt, U.data(), &ldu, &tol, iwork.data(),
          dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1, 1, 1, 1);
  if (info != 0) solver_fail(where, info_message(info, kind, rcond));
  return X;
}

/// The equation's residual at X and the gain K(X), with two scale-aware sizes:
///   mixed          ‖Res‖_F / ‖Mag‖_F
///   componentwise  max_ij |Res_ij| / Mag_ij
/// where Mag is the sum of the magnitudes of the terms, for the CARE
///   Mag = |Aᵀ||X| + |X||A| + |XB+N| |R⁻¹| |XB+N|ᵀ + |Q|,
/// for the DARE  |Aᵀ||X||A| + |X| + |AᵀXB+N| |W⁻¹| |AᵀXB+N|ᵀ + |Q|,  W = R + BᵀXB.
/// Rounding the exact solution to doubles leaves both at ~ε whatever the scaling of
/// the state (a plain ‖Res‖/Σ‖term‖ does not: with entries of A from 1 to 1e10 its
/// floor is ε‖A‖‖X‖/‖AᵀX‖ ≈ 1e-6); a wrong solution makes both O(1).
struct Residual {
  MatrixXd res, K;
  double mixed = INFINITY, componentwise = INFINITY;
};

Residual evaluate(RiccatiKind kind, const Problem& p, const MatrixXd& X) {
  Residual out;
  const MatrixXd aA = p.A.cwiseAbs(), aX = X.cwiseAbs();
  MatrixXd mag;
  if (kind == RiccatiKind::continuous) {
    const MatrixXd XBN = X * p.B + p.N;
    out.K = p.R_llt.solve(XBN.transpose());
    const MatrixXd AtX = p.A.transpose() * X;
    out.res = AtX + AtX.transpose() - XBN * out.K + p.Q;
    const MatrixXd aXBN = XBN.cwiseAbs();
    const MatrixXd aAtX = aA.transpose() * aX;
    mag = aAtX + aAtX.transpose() + aXBN * p.R_inv.cwiseAbs() * aXBN.transpose() + p.Q.cwiseAbs();
  } else {
    const MatrixXd XB = X * p.B;
    const MatrixXd W = p.R + p.B.transpose() * XB;
    const MatrixXd AtXBN = p.A.transpose() * XB + p.N;
    const Eigen::LDLT<MatrixXd> W_ldlt(0.5 * (W + W.transpose()));
    out.K = W_ldlt.solve(AtXBN.transpose());
    out.res = p.A.transpose() * X * p.A - X - AtXBN * out.K + p.Q;
    const MatrixXd Winv = W_ldlt.solve(MatrixXd::Identity(W.rows(), W.cols()));
    const MatrixXd aT = aA.transpose() * aX * p.B.cwiseAbs() + p.N.cwiseAbs();
    mag = aA.transpose() * aX * aA + aX + aT * Winv.cwiseAbs() * aT.transpose() + p.Q.cwiseAbs();
  }
  out.res = 0.5 * (out.res + out.res.transpose());
  if (!out.res.allFinite() || !mag.allFinite() || !out.K.allFinite()) return out;  // ∞, ∞
  const double mnorm = mag.norm();
  out.mixed = mnorm > 0 ? out.res.norm() / mnorm : (out.res.norm() > 0 ? INFINITY : 0.0);
  double worst = 0;
  for (Index j = 0; j < mag.cols(); ++j)
    for (Index i = 0; i < mag.rows(); ++i) {
      const double r = std::abs(out.res(i, j));
      if (r > 0) worst = std::max(worst, mag(i, j) > 0 ? r / mag(i, j) : INFINITY);
    }
  out.componentwise = worst;
  return out;
}

/// Lyapunov (continuous) / Stein (discrete) solve  Acᵀ Y + Y Ac = C  /  Acᵀ Y Ac − Y = C
/// in the coordinates x = diag(s) x̃ (Ãc = S⁻¹AcS, C̃ = SCS, Y = S⁻¹ỸS⁻¹).
bool lyap_scaled(RiccatiKind kind, const MatrixXd& Ac, const MatrixXd& C, const VectorXd& s,
                 MatrixXd& Y) {
  const VectorXd si = s.cwiseInverse();
  const MatrixXd As = si.asDiagonal() * Ac * s.asDiagonal();
  Y = s.asDiagonal() * C * s.asDiagonal();
  if (!detail::sb03md_solve(kind == RiccatiKind::discrete, As, Y)) return false;
  Y = si.asDiagonal() * Y * si.asDiagonal();
  return true;
}

/// Newton correction steps X ← X + Δ with Ac = A − BK(X) (K from the current X):
///   continuous  Acᵀ Δ + Δ Ac = −Res(X),   discrete  Acᵀ Δ Ac − Δ = −Res(X)
/// (exact linearisation of the residual), solved in the balanced coordinates. A step is
/// kept only if it lowers the mixed residual; stops once a step fails to halve it.
void newton_polish(RiccatiKind kind, const Problem& p, const VectorXd& s, MatrixXd& X,
                   Residual& cur, int max_steps) {
  for (int step = 0; step < max_steps && cur.mixed > 0 && std::isfinite(cur.mixed); ++step) {
    MatrixXd D;
    if (!lyap_scaled(kind, p.A - p.B * cur.K, -cur.res, s, D)) return;
    MatrixXd Xn = X + D;
    Xn = 0.5 * (Xn + Xn.transpose());
    Residual next = evaluate(kind, p, Xn);
    if (!(next.mixed < cur.mixed)) return;
    const bool stalled = next.mixed > 0.5 * cur.mixed;
    X = std::move(Xn);
    cur = std::move(next);
    if (stalled) return;
  }
}

/// Newton–Kleinman (continuous) / Hewer (discrete) iteration from a stabilizing K0:
///   X_k from  Acᵀ X + X Ac = −Q_k  /  Acᵀ X Ac − X = −Q_k,
///   Ac = A − B K_k,  Q_k = Q − N K_k − K_kᵀ Nᵀ + K_kᵀ R K_k  (cost of u = −K_k x),
///   K_{k+1} = K(X_k).
/// Every iterate stays stabilizing and X_k decreases monotonically to the stabilizing
/// solution; it does not rely on the Hamiltonian eigenproblem, whose eigenvalue spread
/// (slow modes of 1e-3 next to fast ones of 1e5) is what defeats SB02OD on some stiff
/// filter problems. Keeps the iterate with the smallest mixed residual.
bool kleinman(RiccatiKind kind, const Problem& p, const VectorXd& s, MatrixXd K, MatrixXd& X,
              Residual& best, int max_iter) {
  bool any = false;
  int since_best = 0;
  for (int it = 0; it < max_iter; ++it) {
    const MatrixXd Ac = p.A - p.B * K;
    const MatrixXd NK = p.N * K;
    const MatrixXd Qk = p.Q - NK - NK.transpose() + K.transpose() * p.R * K;
    MatrixXd Xk;
    if (!lyap_scaled(kind, Ac, -Qk, s, Xk)) break;
    Residual r = evaluate(kind, p, Xk);
    if (!std::isfinite(r.mixed)) break;
    const double dK = (r.K - K).norm() / std::max(r.K.norm(), 1e-300);
    K = r.K;
    if (!any || r.mixed < best.mixed) {
      X = std::move(Xk);
      best = std::move(r);
      any = true;
      since_best = 0;
    } else if (++since_best >= 5) {
      break;
    }
    if (dK < 1e-14) break;
  }
  return any;
}

/// Why X is not acceptable (empty if it is); fills the poles.
std::string check_solution(RiccatiKind kind, const Problem& p, const VectorXd& s,
                           const MatrixXd& X, const Residual& r, const RiccatiOptions& opt,
                           double rcond, Eigen::VectorXcd& poles) {
  const bool cont = kind == RiccatiKind::continuous;
  if (!X.allFinite()) return "the computed X is not finite";
  if (!r.K.allFinite())
    return cont ? "the gain R^-1 (B^T X + N^T) is not finite"
                : "R + B^T X B is singular at the computed X";
  const VectorXd si = s.cwiseInverse();
  // closed loop, eigenvalues in the balanced coordinates (an exact similarity)
  poles = eigenvalues(si.asDiagonal() * (p.A - p.B * r.K) * s.asDiagonal());
  const double worst = cont ? poles.real().maxCoeff() : poles.cwiseAbs().maxCoeff();
  if (!(cont ? worst < 0 : worst < 1))
    return std::string("the computed X does not stabilize the closed loop (") +
           (cont ? "max Re eig(A-BK) = " : "max |eig(A-BK)| = ") + num(worst) +
           "): no stabilizing solution: (A,B) not stabilizable or (Q,A) has an unobservable "
           "mode on the " + (cont ? "imaginary axis" : "unit circle");
  if (!(r.mixed <= opt.max_residual))
    return "relative residual " + num(r.mixed) + " of the computed X exceeds " +
           num(opt.max_residual) + " (problem too ill-conditioned; SB02OD rcond " + num(rcond) + ")";
  Eigen::SelfAdjointEigenSolver<MatrixXd> xs(s.asDiagonal() * X * s.asDiagonal(),
                                             Eigen::EigenvaluesOnly);
  const double xmin = xs.eigenvalues().minCoeff();
  const double xmag = xs.eigenvalues().cwiseAbs().maxCoeff();
  if (xmin < -1e-8 * xmag)
    return "the computed X is not positive semidefinite (smallest eigenvalue " + num(xmin) +
           ", largest " + num(xmag) + ", balanced coordinates)";
  return {};
}

RiccatiSolution solve_impl(const char* where, RiccatiKind kind, const MatrixXd& A0,
                           const MatrixXd& B0, const MatrixXd& Q0, const MatrixXd& R0,
                           const MatrixXd& N0, const RiccatiOptions& opt) {
  const Problem p = check_inputs(where, A0, B0, Q0, R0, N0);
  const Index n = p.A.rows(), m = p.B.cols();
  const bool cont = kind == RiccatiKind::continuous;

  // x = S x̃:  Ã = S⁻¹AS, B̃ = S⁻¹B, Q̃ = SQS, Ñ = SN, X = S⁻¹X̃S⁻¹ (all exact).
  const VectorXd s = opt.balance ? symplectic_scaling(p) : VectorXd::Ones(n);
  const VectorXd si = s.cwiseInverse();

  RiccatiSolution sol;
  std::string primary_error;
  MatrixXd X;
  Residual r;
  try {
    const MatrixXd Xs = call_sb02od(where, kind, si.asDiagonal() * p.A * s.asDiagonal(),
                                    si.asDiagonal() * p.B, s.asDiagonal() * p.Q * s.asDiagonal(),
                                    p.R, s.asDiagonal() * p.N, p.has_N, sol.rcond);
    X = si.asDiagonal() * Xs * si.asDiagonal();
    X = 0.5 * (X + X.transpose());  // SB02OD symmetrizes; the scaling is exact
    r = evaluate(kind, p, X);
    if (opt.newton_steps > 0 && X.allFinite())
      newton_polish(kind, p, s, X, r, opt.newton_steps);
    primary_error = check_solution(kind, p, s, X, r, opt, sol.rcond, sol.closed_loop_poles);
  } catch (const std::runtime_error& e) {
    primary_error = e.what();
  }
  if (primary_error.empty()) {
    sol.method = "SB02OD";
  } else {
    // Fallback: Newton–Kleinman from a stabilizing gain — K = 0 if A itself is stable,
    // else SB02OD's gain if that one stabilizes.
    std::optional<MatrixXd> K0;
    const Eigen::VectorXcd ol = eigenvalues(si.asDiagonal() * p.A * s.asDiagonal());
    if (cont ? ol.real().maxCoeff() < 0 : ol.cwiseAbs().maxCoeff() < 1) {
      K0 = MatrixXd::Zero(m, n);
    } else if (r.K.size() && r.K.allFinite()) {
      const Eigen::VectorXcd cl = eigenvalues(si.asDiagonal() * (p.A - p.B * r.K) * s.asDiagonal());
      if (cont ? cl.real().maxCoeff() < 0 : cl.cwiseAbs().maxCoeff() < 1) K0 = r.K;
    }
    std::string fallback_error = "no stabilizing initial gain for a Newton-Kleinman fallback";
    if (K0 && opt.kleinman_iterations > 0) {
      MatrixXd Xk;
      Residual rk;
      // Lyapunov solves in the user's coordinates: in the Hamiltonian-balanced ones the
      // iteration was seen to lose stability on stiff filter problems.
      if (kleinman(kind, p, VectorXd::Ones(n), *K0, Xk, rk, opt.kleinman_iterations)) {
        if (opt.newton_steps > 0) newton_polish(kind, p, s, Xk, rk, opt.newton_steps);
        fallback_error = check_solution(kind, p, s, Xk, rk, opt, sol.rcond, sol.closed_loop_poles);
        if (fallback_error.empty()) {
          X = std::move(Xk);
          r = std::move(rk);
          sol.method = "Newton-Kleinman";
        }
      } else {
        fallback_error = "Newton-Kleinman fallback: a Lyapunov solve failed";
      }
    }
    if (!fallback_error.empty()) {
      if (primary_error.rfind(where, 0) != 0) primary_error = std::string(where) + ": " + primary_error;
      throw std::runtime_error(primary_error + (K0 ? " [fallback: " + fallback_error + "]" : ""));
    }
  }
  sol.residual = r.mixed;
  sol.componentwise_residual = r.componentwise;
  sol.X = std::move(X);
  sol.K = std::move(r.K);
  return sol;
}

const char* name_of(RiccatiKind k) {
  return k == RiccatiKind::continuous ? "solve_care" : "solve_dare";
}

}  // namespace

double care_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& N, const MatrixXd& X) {
  const Problem p = check_inputs("care_residual", A, B, Q, R, N);
  require_shape("care_residual", "X", X, A.rows(), A.rows(), "A is n x n");
  return evaluate(RiccatiKind::continuous, p, X).mixed;
}

double dare_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& N, const MatrixXd& X) {
  const Problem p = check_inputs("dare_residual", A, B, Q, R, N);
  require_shape("dare_residual", "X", X, A.rows(), A.rows(), "A is n x n");
  return evaluate(RiccatiKind::discrete, p, X).mixed;
}

RiccatiSolution solve_riccati(RiccatiKind kind, const MatrixXd& A, const MatrixXd& B,
                              const MatrixXd& Q, const MatrixXd& R, const MatrixXd& N,
                              const RiccatiOptions& options) {
  return solve_impl(name_of(kind), kind, A, B, Q, R, N, options);
}

MatrixXd solve_care(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  return solve_impl("solve_care", RiccatiKind::continuous, A, B, Q, R, MatrixXd(), {}).X;
}

MatrixXd solve_care(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                    const MatrixXd& N, const RiccatiOptions& options) {
  return solve_impl("solve_care", RiccatiKind::continuous, A, B, Q, R, N, options).X;
}

MatrixXd solve_dare(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  return solve_impl("solve_dare", RiccatiKind::discrete, A, B, Q, R, MatrixXd(), {}).X;
}

MatrixXd solve_dare(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                    const MatrixXd& N, const RiccatiOptions& options) {
  return solve_impl("solve_dare", RiccatiKind::discrete, A, B, Q, R, N, options).X;
}

namespace {
LqrGain to_gain(RiccatiSolution&& s) {
  return LqrGain{std::move(s.K), std::move(s.X), std::move(s.closed_loop_poles)};
}
}  // namespace

LqrGain lqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  return to_gain(solve_impl("lqr", RiccatiKind::continuous, A, B, Q, R, MatrixXd(), {}));
}

LqrGain lqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
            const MatrixXd& N, const RiccatiOptions& options) {
  return to_gain(solve_impl("lqr", RiccatiKind::continuous, A, B, Q, R, N, options));
}

LqrGain dlqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  return to_gain(solve_impl("dlqr", RiccatiKind::discrete, A, B, Q, R, MatrixXd(), {}));
}

LqrGain dlqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
             const MatrixXd& N, const RiccatiOptions& options) {
  return to_gain(solve_impl("dlqr", RiccatiKind::discrete, A, B, Q, R, N, options));
}

}  // namespace flexlab
