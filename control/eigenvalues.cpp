#include "control/eigenvalues.h"

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/matrix_checks.h"

extern "C" void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a,
                       const int* lda, double* wr, double* wi, double* vl, const int* ldvl,
                       double* vr, const int* ldvr, double* work, const int* lwork, int* info,
                       std::size_t jobvl_len, std::size_t jobvr_len);

namespace flexlab {

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& A) {
  require_square("eigenvalues", "A", A);
  require_finite("eigenvalues", "A", A);
  const int n = static_cast<int>(A.rows());
  Eigen::MatrixXd a = A;
  std::vector<double> wr(n), wi(n);
  double dummy = 0;
  const int one = 1;
  int info = 0;
  const int lwork = 8 * n + 64;
  std::vector<double> work(lwork);
  dgeev_("N", "N", &n, a.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one,
         work.data(), &lwork, &info, 1, 1);
  if (info != 0)
    throw std::runtime_error("eigenvalues: LAPACK dgeev failed (INFO=" + std::to_string(info) +
                             ", QR algorithm did not converge)");
  Eigen::VectorXcd out(n);
  for (int i = 0; i < n; ++i) out(i) = {wr[i], wi[i]};
  return out;
}

}  // namespace flexlab
