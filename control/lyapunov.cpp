#include "control/lyapunov.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/matrix_checks.h"

extern "C" void sb03md_(const char* dico, const char* job, const char* fact, const char* trana,
                        const int* n, double* a, const int* lda, double* u, const int* ldu,
                        double* c, const int* ldc, double* scale, double* sep, double* ferr,
                        double* wr, double* wi, int* iwork, double* dwork, const int* ldwork,
                        int* info, std::size_t dico_len, std::size_t job_len,
                        std::size_t fact_len, std::size_t trana_len);

namespace flexlab {

namespace detail {

bool sb03md_solve(bool discrete, const Eigen::MatrixXd& A, Eigen::MatrixXd& C) {
  const int n = static_cast<int>(A.rows());
  Eigen::MatrixXd a = A, U(n, n);
  std::vector<double> wr(n), wi(n);
  // JOB='X', FACT='N': LDWORK >= max(n², 3n); more helps dgees' blocking.
  const int ldwork = std::max(n * n, 3 * n) + 64 * n;
  std::vector<double> dwork(ldwork);
  double scale = 1, sep = 0, ferr = 0;
  int info = 0, iwork = 0;  // IWORK is not referenced for JOB='X'
  const char dico = discrete ? 'D' : 'C';
  sb03md_(&dico, "X", "N", "N", &n, a.data(), &n, U.data(), &n, C.data(), &n, &scale, &sep,
          &ferr, wr.data(), wi.data(), &iwork, dwork.data(), &ldwork, &info, 1, 1, 1, 1);
  // INFO = n+1: (nearly) common eigenvalues of A and −Aᵀ (or reciprocal ones);
  // SB03MD then perturbed the problem, which we do not accept.
  if (info != 0 || !(scale > 0)) return false;
  if (scale != 1.0) C /= scale;
  C = 0.5 * (C + C.transpose());
  return C.allFinite();
}

}  // namespace detail

namespace {

Eigen::MatrixXd solve(bool discrete, const char* where, const Eigen::MatrixXd& A,
                      const Eigen::MatrixXd& C) {
  require_square(where, "A", A);
  require_finite(where, "A", A);
  require_shape(where, "C", C, A.rows(), A.rows(), "A is " + std::to_string(A.rows()) + "x" +
                                                        std::to_string(A.rows()));
  require_finite(where, "C", C);
  if (!is_symmetric(C)) throw std::invalid_argument(std::string(where) + ": C must be symmetric");
  Eigen::MatrixXd X = 0.5 * (C + C.transpose());
  if (!detail::sb03md_solve(discrete, A, X))
    throw std::runtime_error(std::string(where) +
                             (discrete ? ": A has (nearly) reciprocal eigenvalues λi·λj = 1"
                                       : ": A and -A^T have (nearly) common eigenvalues λi + λj = 0") +
                             ", the equation is singular (SB03MD)");
  return X;
}

}  // namespace

Eigen::MatrixXd solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  return solve(false, "solve_lyapunov", A, C);
}

Eigen::MatrixXd solve_stein(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  return solve(true, "solve_stein", A, C);
}

}  // namespace flexlab
