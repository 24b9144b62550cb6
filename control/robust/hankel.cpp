#include "control/robust/hankel.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/matrix_checks.h"

// SLICOT 5.0, Fortran calling convention (see control/riccati.cpp): arguments by
// pointer, column-major arrays, hidden CHARACTER lengths appended. AB13AD is a DOUBLE
// PRECISION FUNCTION (the Hankel norm σ_1 of the stable part).
extern "C" {
double ab13ad_(const char* dico, const char* equil, const int* n, const int* m, const int* p,
               const double* alpha, double* a, const int* lda, double* b, const int* ldb,
               double* c, const int* ldc, int* ns, double* hsv, double* dwork,
               const int* ldwork, int* info, std::size_t dico_len, std::size_t equil_len);
void ab09ed_(const char* dico, const char* equil, const char* ordsel, const int* n, const int* m,
             const int* p, int* nr, const double* alpha, double* a, const int* lda, double* b,
             const int* ldb, double* c, const int* ldc, double* d, const int* ldd, int* ns,
             double* hsv, const double* tol1, const double* tol2, int* iwork, double* dwork,
             const int* ldwork, int* iwarn, int* info, std::size_t dico_len,
             std::size_t equil_len, std::size_t ordsel_len);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// AB09ED needs ~3.5 n² doubles of workspace plus copies; beyond this the O(n³) work
// (and the int sizes of the Fortran interface) are not what this wrapper is for.
constexpr Index kMaxStates = 2000;

/// The SLICOT boundary: alpha itself for a continuous system (≤ 0), alpha in (0, 1]
/// for a discrete one (alpha ≤ 0 there means the unit circle, 1).
double checked_alpha(const char* where, const StateSpace& sys, double alpha) {
  if (!std::isfinite(alpha)) fail_argument(where, "alpha must be finite, is " + num(alpha));
  if (is_discrete(sys)) {
    if (alpha <= 0) return 1.0;
    if (alpha > 1)
      fail_argument(where, "alpha = " + num(alpha, 6) +
                      " is out of range for a discrete system: the boundary |z| = alpha must "
                      "be in (0, 1] (alpha <= 0 means 1, the unit circle)");
    return alpha;
  }
  if (alpha > 0)
    fail_argument(where, "alpha = " + num(alpha, 6) +
                    " is out of range for a continuous system: the boundary Re(s) = alpha "
                    "must be <= 0 (0: the imaginary axis)");
  return alpha;
}

void check_size(const char* where, const StateSpace& sys) {
  if (num_states(sys) > kMaxStates)
    fail_argument(where, "sys has " + std::to_string(num_states(sys)) +
                    " states, more than the limit of " + std::to_string(kMaxStates));
}

/// The meaning of INFO > 0, shared by AB13AD (1 … 4) and AB09ED (1 … 6).
std::string info_meaning(int info, bool discrete) {
  switch (info) {
    case 1: return "the computation of the ordered real Schur form of A failed";
    case 2:
      return "the separation of the alpha-stable and alpha-unstable diagonal blocks failed "
             "(eigenvalues very close to each other across the boundary alpha)";
    case 3:
      return std::string("the alpha-stable part is only just stable: it has eigenvalues very "
                         "near the ") +
             (discrete ? "unit circle" : "imaginary axis") +
             " (choose alpha below them to move them to the kept unstable part)";
    case 4: return "the computation of the Hankel singular values failed";
    case 5:
      return "the computation of the stable projection in the Hankel-norm approximation "
             "failed";
    case 6:
      return "the order of the computed stable projection differs from the order of the "
             "Hankel-norm approximation";
    default: return "internal error of the flexlab wrapper";
  }
}

[[noreturn]] void slicot_fail(const char* where, const char* routine, int info, bool discrete) {
  throw std::runtime_error(std::string(where) + ": SLICOT " + routine + " INFO=" +
                           std::to_string(info) + ": " + info_meaning(info, discrete));
}

/// AB13AD on copies of (A, B, C): the stable part's σ (NS of them) and NS.
HankelSingularValues ab13ad(const char* where, const StateSpace& sys, double alpha) {
  const int n = static_cast<int>(num_states(sys)), m = static_cast<int>(num_inputs(sys)),
            p = static_cast<int>(num_outputs(sys));
  HankelSingularValues out;
  if (n == 0) return out;
  MatrixXd a = sys.A, b = sys.B, c = sys.C;
  const int lda = n, ldb = n, ldc = p;
  // Documented minimum: N*(MAX(N,M,P)+5) + N*(N+1)/2.
  const int ldwork = std::max(1, n * (std::max({n, m, p}) + 5) + n * (n + 1) / 2);
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  VectorXd hsv = VectorXd::Zero(n);
  int ns = 0, info = 0;
  const char* dico = is_discrete(sys) ? "D" : "C";
  // EQUIL = 'S': TB01ID scaling of (A, B, C) first (a similarity; σ are invariant).
  ab13ad_(dico, "S", &n, &m, &p, &alpha, a.data(), &lda, b.data(), &ldb, c.data(), &ldc, &ns,
          hsv.data(), dwork.data(), &ldwork, &info, 1, 1);
  if (info != 0) slicot_fail(where, "AB13AD", info, is_discrete(sys));
  out.sigma = hsv.head(ns);
  out.unstable = n - ns;
  return out;
}

}  // namespace

HankelSingularValues hankel_singular_values(const StateSpace& sys, double alpha) {
  const char* where = "hankel_singular_values";
  validate(sys, where);
  const double a = checked_alpha(where, sys, alpha);
  check_size(where, sys);
  return ab13ad(where, sys, a);
}

HankelReduction hankel_norm_reduction(const StateSpace& sys, int order, double alpha) {
  const char* where = "hankel_norm_reduction";
  validate(sys, where);
  const double al = checked_alpha(where, sys, alpha);
  const Index n_states = num_states(sys);
  if (order < 0 || order > n_states)
    fail_argument(where, "order = " + std::to_string(order) + " is out of range: it must be in 0 ... " +
                    std::to_string(n_states) + " (the states of sys)");
  check_size(where, sys);
  HankelReduction out;
  if (n_states == 0) {
    out.reduced = sys;
    out.sigma = VectorXd(0);
    return out;
  }
  // The split first (same routine family, same scaling as AB09ED): the unstable part is
  // kept whole, so order below its size is an error of the caller, not a warning.
  const HankelSingularValues pre = ab13ad(where, sys, al);
  if (order < pre.unstable)
    fail_argument(where, "order = " + std::to_string(order) + " is below the " +
                    std::to_string(pre.unstable) + " alpha-unstable states of sys (poles with " +
                    (is_discrete(sys) ? "|z| >= " : "Re(s) >= ") + num(al, 6) +
                    "), which are kept whole");

  const int n = static_cast<int>(n_states), m = static_cast<int>(num_inputs(sys)),
            p = static_cast<int>(num_outputs(sys));
  MatrixXd a = sys.A, b = sys.B, c = sys.C, d = sys.D;
  const int lda = n, ldb = n, ldc = p, ldd = p;
  // Documented minimum LDWORK >= MAX(LDW1, LDW2),
  //   LDW1 = N*(2*N + MAX(N,M,P) + 5) + N*(N+1)/2,
  //   LDW2 = N*(M+P+2) + 2*M*P + MIN(N,M) + MAX(3*M+1, MIN(N,M)+P);
  // LIWORK = MAX(1,M) (continuous), MAX(1,N,M) (discrete).
  const int ldw1 = n * (2 * n + std::max({n, m, p}) + 5) + n * (n + 1) / 2;
  const int ldw2 = n * (m + p + 2) + 2 * m * p + std::min(n, m) +
                   std::max(3 * m + 1, std::min(n, m) + p);
  const int ldwork = std::max({1, ldw1, ldw2});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> iwork(static_cast<std::size_t>(std::max({1, n, m})));
  VectorXd hsv = VectorXd::Zero(n);
  int nr = order, ns = 0, iwarn = 0, info = 0;
  // TOL1 is ignored with ORDSEL = 'F'; TOL2 <= 0: the default NS·ε·σ_1 for the order of
  // a minimal realization of the stable part.
  const double tol1 = 0, tol2 = 0;
  const char* dico = is_discrete(sys) ? "D" : "C";
  ab09ed_(dico, "S", "F", &n, &m, &p, &nr, &al, a.data(), &lda, b.data(), &ldb, c.data(), &ldc,
          d.data(), &ldd, &ns, hsv.data(), &tol1, &tol2, iwork.data(), dwork.data(), &ldwork,
          &iwarn, &info, 1, 1, 1);
  if (info != 0) slicot_fail(where, "AB09ED", info, is_discrete(sys));
  // IWARN = 1: order above the minimal order of the stable part (NR lowered to it);
  // IWARN = 2 cannot happen (order >= unstable was checked). A multiple σ at the cut
  // also lowers NR. Either way the reduced model has the NR states AB09ED returns.
  out.reduced = StateSpace{a.topLeftCorner(nr, nr), b.topRows(nr), c.leftCols(nr), d, sys.Ts};
  out.sigma = hsv.head(ns);
  out.unstable = n - ns;
  const Index k = std::max<Index>(0, nr - out.unstable);
  if (k < ns) {
    out.lower_bound = out.sigma(k);
    out.upper_bound = 2.0 * out.sigma.tail(ns - k).sum();
  }
  return out;
}

}  // namespace flexlab
