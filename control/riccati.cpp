#include "control/riccati.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/eigenvalues.h"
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
void sb03md_(const char* dico, const char* job, const char* fact, const char* trana,
             const int* n, double* a, const int* lda, double* u, const int* ldu, double* c,
             const int* ldc, double* scale, double* sep, double* ferr, double* wr, double* wi,
             int* iwork, double* dwork, const int* ldwork, int* info, std::size_t dico_len,
             std::size_t job_len, std::size_t fact_len, std::size_t trana_len);
void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t job_len);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string num(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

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
  const int n2 = static_cast<int>(2 * n);
  int ilo = 0, ihi = 0, info = 0;
  VectorXd d(2 * n);
  dgebal_("S", &n2, M.data(), &n2, &ilo, &ihi, d.data(), &info, 1);
  VectorXd s = VectorXd::Ones(n);
  if (info != 0) return s;  // balancing is an optimisation; never fatal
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

/// The equation's residual at X, the gain K(X), and the componentwise relative
/// residual  max_ij |Res_ij| / (sum of |terms|)_ij, e.g. for the CARE
///   |Res| / (|Aᵀ||X| + |X||A| + |XB+N||R⁻¹||XB+N|ᵀ + |Q|).
/// Unlike a normwise ratio this is invariant under diagonal state scaling, so it
/// measures the same thing in physical and in balanced coordinates: how many digits
/// of each entry of the equation hold, given the size of what is being added up.
struct Residual {
  MatrixXd res, K;
  double rel = 0;
};

double componentwise(const MatrixXd& res, const MatrixXd& mag) {
  double worst = 0;
  for (Index j = 0; j < res.cols(); ++j)
    for (Index i = 0; i < res.rows(); ++i) {
      const double r = std::abs(res(i, j));
      if (r == 0) continue;
      worst = std::max(worst, mag(i, j) > 0 ? r / mag(i, j)
                                            : std::numeric_limits<double>::infinity());
    }
  return worst;
}

Residual evaluate(RiccatiKind kind, const Problem& p, const MatrixXd& X) {
  Residual out;
  const MatrixXd aA = p.A.cwiseAbs(), aX = X.cwiseAbs();
  if (kind == RiccatiKind::continuous) {
    const MatrixXd XBN = X * p.B + p.N;
    out.K = p.R_llt.solve(XBN.transpose());
    const MatrixXd AtX = p.A.transpose() * X;
    out.res = AtX + AtX.transpose() - XBN * out.K + p.Q;
    const MatrixXd aXBN = XBN.cwiseAbs();
    const MatrixXd aAtX = aA.transpose() * aX;
    const MatrixXd mag = aAtX + aAtX.transpose() + aXBN * p.R_inv.cwiseAbs() * aXBN.transpose() +
                         p.Q.cwiseAbs();
    out.rel = componentwise(out.res, mag);
  } else {
    const MatrixXd XB = X * p.B;
    const MatrixXd W = p.R + p.B.transpose() * XB;
    const MatrixXd AtXBN = p.A.transpose() * XB + p.N;
    Eigen::LDLT<MatrixXd> W_ldlt(0.5 * (W + W.transpose()));
    out.K = W_ldlt.solve(AtXBN.transpose());
    out.res = p.A.transpose() * X * p.A - X - AtXBN * out.K + p.Q;
    const MatrixXd Winv = W_ldlt.solve(MatrixXd::Identity(W.rows(), W.cols()));
    const MatrixXd aT = (aA.transpose() * aX * p.B.cwiseAbs() + p.N.cwiseAbs());
    const MatrixXd mag = aA.transpose() * aX * aA + aX + aT * Winv.cwiseAbs() * aT.transpose() +
                         p.Q.cwiseAbs();
    out.rel = componentwise(out.res, mag);
  }
  out.res = 0.5 * (out.res + out.res.transpose());
  return out;
}

/// Newton correction steps X ← X + Δ with Ac = A − BK(X):
///   continuous  Acᵀ Δ + Δ Ac = −Res(X),   discrete  Acᵀ Δ Ac − Δ = −Res(X)
/// (SLICOT SB03MD, Bartels–Stewart, solved in the balanced coordinates x = diag(s) x̃:
/// Ãc = S⁻¹AcS, right side −S Res S, Δ = S⁻¹Δ̃S⁻¹). Stops when the componentwise
/// residual no longer halves or the Lyapunov solve fails; never makes X worse.
void newton_refine(RiccatiKind kind, const Problem& p, const VectorXd& s, MatrixXd& X,
                   Residual& cur, int max_steps) {
  const int n = static_cast<int>(p.A.rows());
  const char dico = kind == RiccatiKind::continuous ? 'C' : 'D';
  const VectorXd si = s.cwiseInverse();
  std::vector<double> wr(n), wi(n), dwork(std::max(n * n, 3 * n) + 64 * n);
  const int ldwork = static_cast<int>(dwork.size());
  MatrixXd U(n, n);
  for (int step = 0; step < max_steps && cur.rel > 0; ++step) {
    if (!cur.K.allFinite()) return;
    MatrixXd Ac = si.asDiagonal() * (p.A - p.B * cur.K) * s.asDiagonal();
    MatrixXd D = -(s.asDiagonal() * cur.res * s.asDiagonal());
    double scale = 1, sep = 0, ferr = 0;
    int info = 0, idum = 0;
    sb03md_(&dico, "X", "N", "N", &n, Ac.data(), &n, U.data(), &n, D.data(), &n, &scale, &sep,
            &ferr, wr.data(), wi.data(), &idum, dwork.data(), &ldwork, &info, 1, 1, 1, 1);
    if (info != 0 || !(scale > 0) || !D.allFinite()) return;
    MatrixXd Xn = X + si.asDiagonal() * (D / scale) * si.asDiagonal();
    Xn = 0.5 * (Xn + Xn.transpose());
    Residual next = evaluate(kind, p, Xn);
    if (!(next.rel < cur.rel)) return;
    const bool stalled = next.rel > 0.5 * cur.rel;
    X = std::move(Xn);
    cur = std::move(next);
    if (stalled) return;
  }
}

RiccatiSolution solve_impl(const char* where, RiccatiKind kind, const MatrixXd& A0,
                           const MatrixXd& B0, const MatrixXd& Q0, const MatrixXd& R0,
                           const MatrixXd& N0, const RiccatiOptions& opt) {
  const Problem p = check_inputs(where, A0, B0, Q0, R0, N0);
  const Index n = p.A.rows();
  const bool cont = kind == RiccatiKind::continuous;

  // x = S x̃:  Ã = S⁻¹AS, B̃ = S⁻¹B, Q̃ = SQS, Ñ = SN, X = S⁻¹X̃S⁻¹ (all exact).
  const VectorXd s = opt.balance ? symplectic_scaling(p) : VectorXd::Ones(n);
  const VectorXd si = s.cwiseInverse();
  const MatrixXd As = si.asDiagonal() * p.A * s.asDiagonal();
  const MatrixXd Bs = si.asDiagonal() * p.B;
  const MatrixXd Qs = s.asDiagonal() * p.Q * s.asDiagonal();
  const MatrixXd Ns = s.asDiagonal() * p.N;

  RiccatiSolution sol;
  const MatrixXd Xs = call_sb02od(where, kind, As, Bs, Qs, p.R, Ns, p.has_N, sol.rcond);
  MatrixXd X = si.asDiagonal() * Xs * si.asDiagonal();
  if (!X.allFinite()) solver_fail(where, "SB02OD returned a non-finite solution");
  if (!is_symmetric(X)) solver_fail(where, "SB02OD returned a non-symmetric solution");
  X = 0.5 * (X + X.transpose());

  Residual r = evaluate(kind, p, X);
  if (opt.newton_steps > 0) newton_refine(kind, p, s, X, r, opt.newton_steps);
  if (!r.K.allFinite())
    solver_fail(where, cont ? "the gain R^-1 (B^T X + N^T) is not finite"
                            : "R + B^T X B is singular at the computed X");

  // Closed loop, eigenvalues in the balanced coordinates (exact similarity).
  sol.closed_loop_poles = eigenvalues(si.asDiagonal() * (p.A - p.B * r.K) * s.asDiagonal());
  const double margin = cont ? sol.closed_loop_poles.real().maxCoeff()
                             : sol.closed_loop_poles.cwiseAbs().maxCoeff() - 1.0;
  if (!(margin < 0))
    solver_fail(where,
                std::string("the computed X does not stabilize the closed loop (") +
                    (cont ? "max Re eig(A-BK) = " : "max |eig(A-BK)| = ") +
                    num(cont ? margin : margin + 1.0) +
                    "): no stabilizing solution: (A,B) not stabilizable or (Q,A) has an "
                    "unobservable mode on the " +
                    (cont ? "imaginary axis" : "unit circle"));

  sol.residual = r.rel;
  if (!(sol.residual <= opt.max_residual))
    solver_fail(where, "componentwise relative residual " + num(sol.residual) +
                           " of the computed X exceeds " + num(opt.max_residual) +
                           " (problem too ill-conditioned; SB02OD rcond " + num(sol.rcond) + ")");

  Eigen::SelfAdjointEigenSolver<MatrixXd> xs(s.asDiagonal() * X * s.asDiagonal(),
                                             Eigen::EigenvaluesOnly);
  const double xmin = xs.eigenvalues().minCoeff();
  const double xmag = xs.eigenvalues().cwiseAbs().maxCoeff();
  if (xmin < -1e-8 * xmag)
    solver_fail(where, "the computed X is not positive semidefinite (smallest eigenvalue " +
                           num(xmin) + ", largest " + num(xmag) + ", balanced coordinates)");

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
  return evaluate(RiccatiKind::continuous, p, X).rel;
}

double dare_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& N, const MatrixXd& X) {
  const Problem p = check_inputs("dare_residual", A, B, Q, R, N);
  require_shape("dare_residual", "X", X, A.rows(), A.rows(), "A is n x n");
  return evaluate(RiccatiKind::discrete, p, X).rel;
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
