#include "control/balance.h"

#include <cstddef>

extern "C" void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo,
                        int* ihi, double* scale, int* info, std::size_t job_len);

namespace flexlab {

Eigen::VectorXd balancing_scaling(const Eigen::MatrixXd& M) {
  const Eigen::Index n = M.rows();
  if (n == 0 || M.cols() != n || !M.allFinite()) return Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd a = M;
  const int ni = static_cast<int>(n);
  int ilo = 0, ihi = 0, info = 0;
  Eigen::VectorXd d(n);
  dgebal_("S", &ni, a.data(), &ni, &ilo, &ihi, d.data(), &info, 1);
  if (info != 0 || !d.allFinite() || (d.array() <= 0).any()) return Eigen::VectorXd::Ones(n);
  return d;
}

}  // namespace flexlab
