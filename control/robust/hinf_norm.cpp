#include "control/robust/hinf_norm.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/matrix_checks.h"

// SLICOT 5.0, Fortran calling convention (see control/riccati.cpp): arguments by
// pointer, column-major arrays, COMPLEX*16 = std::complex<double>, hidden CHARACTER
// lengths appended.
extern "C" {
void ab13dd_(const char* dico, const char* jobe, const char* equil, const char* jobd,
             const int* n, const int* m, const int* p, double* fpeak, const double* a,
             const int* lda, const double* e, const int* lde, const double* b, const int* ldb,
             const double* c, const int* ldc, const double* d, const int* ldd, double* gpeak,
             const double* tol, int* iwork, double* dwork, const int* ldwork,
             std::complex<double>* cwork, const int* lcwork, int* info, std::size_t dico_len,
             std::size_t jobe_len, std::size_t equil_len, std::size_t jobd_len);
}

namespace flexlab {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

// The documented workspace bound is ~15 n² doubles plus (n+m)(n+p) complex.
constexpr Index kMaxStates = 2000;

std::string info_meaning(int info) {
  switch (info) {
    case 1: return "the matrix E is (numerically) singular (internal error: E = I here)";
    case 2:
      return "the QR (or QZ) algorithm computing the eigenvalues of A or of the Hamiltonian "
             "(symplectic) pencil did not converge";
    case 3: return "the SVD computing the singular values of G did not converge";
    case 4:
      return "the gamma iteration did not converge in 30 iterations: the tolerance is too "
             "small (increase tol)";
    default: return "internal error of the flexlab wrapper";
  }
}

}  // namespace

HinfNorm hinf_norm(const StateSpace& sys, double tol) {
  const char* where = "hinf_norm";
  validate(sys, where);
  if (!(tol > 0 && tol < 1))
    fail_argument(where, "tol = " + num(tol) + " is out of range: it must be in (0, 1)");
  const Index n_states = num_states(sys);
  if (n_states > kMaxStates)
    fail_argument(where, "sys has " + std::to_string(n_states) +
                    " states, more than the limit of " + std::to_string(kMaxStates));
  constexpr double inf = std::numeric_limits<double>::infinity();
  const bool discrete = is_discrete(sys);

  // No dynamics (no states, B = 0 or C = 0): G ≡ D. AB13DD would report FPEAK = 0;
  // the header's convention for σ̄(D) is ω = ∞.
  if (n_states == 0 || sys.B.isZero(0) || sys.C.isZero(0)) {
    const double s = Eigen::JacobiSVD<MatrixXd>(sys.D).singularValues()(0);
    return HinfNorm{s, inf};
  }

  const int n = static_cast<int>(n_states), m = static_cast<int>(num_inputs(sys)),
            p = static_cast<int>(num_outputs(sys));
  const bool with_d = !sys.D.isZero(0);
  const int lda = n, lde = 1, ldb = n, ldc = p, ldd = p;
  // The documented "easily computable upper bound" of the minimal LDWORK:
  //   15 N² + P² + M² + (6N+3)(P+M) + 4PM + NM + 22N + 7 MIN(P,M),
  // and LCWORK >= (N+M)(N+P) + 2 MIN(P,M) + MAX(P,M).
  const int ldwork = std::max(1, 15 * n * n + p * p + m * m + (6 * n + 3) * (p + m) + 4 * p * m +
                                     n * m + 22 * n + 7 * std::min(p, m));
  const int lcwork = std::max(1, (n + m) * (n + p) + 2 * std::min(p, m) + std::max(p, m));
  std::vector<int> iwork(static_cast<std::size_t>(n));
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<std::complex<double>> cwork(static_cast<std::size_t>(lcwork));
  // FPEAK on entry: the initial guess, "none" = (0, 1). FPEAK(2) = 0 codes ω = ∞ (on
  // exit too), GPEAK(2) = 0 an infinite norm.
  double fpeak[2] = {0.0, 1.0}, gpeak[2] = {0.0, 1.0};
  const double e_dummy = 0;  // JOBE = 'I': E is not referenced
  int info = 0;
  // JOBE = 'I' (standard system), EQUIL = 'S' (TB01ID scaling of the copies used for the
  // frequency evaluations), JOBD = 'D' / 'Z' as D is nonzero or zero.
  ab13dd_(discrete ? "D" : "C", "I", "S", with_d ? "D" : "Z", &n, &m, &p, fpeak, sys.A.data(), &lda,
          &e_dummy, &lde, sys.B.data(), &ldb, sys.C.data(), &ldc, sys.D.data(), &ldd, gpeak, &tol,
          iwork.data(), dwork.data(), &ldwork, cwork.data(), &lcwork, &info, 1, 1, 1, 1);
  if (info != 0)
    throw std::runtime_error(std::string(where) + ": SLICOT AB13DD INFO=" + std::to_string(info) +
                             ": " + info_meaning(info));
  HinfNorm out;
  out.norm = gpeak[1] == 0 ? inf : gpeak[0];
  if (fpeak[1] == 0) {
    out.omega = inf;
  } else {
    // Continuous: ω [rad/s]; discrete: θ = ω·Ts in [0, π] [rad per sample].
    out.omega = discrete ? fpeak[0] / sys.Ts : fpeak[0];
  }
  return out;
}

}  // namespace flexlab
